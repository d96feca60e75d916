# N objrec-service instances on one DDS domain in containers (docs/deployment.md). Not run by CI.
#   docker compose -f deploy/compose.yaml up --build --scale objrec=3
# Each replica has its own service id (the host name and a random suffix: with host networking the replicas
# share the host name, and each has pid 1) and reads its own copy of the demo database.
# Host networking keeps DDS discovery as on the host (multicast, or the peers file for networks without it).
services:
  objrec:
    build:
      context: ..
      dockerfile_inline: |
        FROM debian:12
        COPY . /src/objrec
        WORKDIR /src/objrec
        RUN bash scripts/setup.sh && bash scripts/build.sh \
            && build/tests/datagen/objrec-datagen --preset demo --out /demo/dataset --quiet \
            && build/clients/objrec-enroll --db /demo/models.db import --dataset /demo/dataset
    network_mode: host
    environment:
      # uncomment on a network without multicast, with the hosts in the file:
      # CYCLONEDDS_URI: file:///etc/objrec/cyclonedds-peers.xml
      OBJREC_WORKERS: "1"
    volumes:
      - ./cyclonedds-peers.xml:/etc/objrec/cyclonedds-peers.xml:ro
    # one line for bash: a folded YAML block would keep the more-indented lines' breaks
    command:
      - bash
      - -c
      - >-
        cp /demo/models.db /tmp/models.db && exec /src/objrec/build/service/dds/objrec-service --db /tmp/models.db
        --domain 0 --workers "$$OBJREC_WORKERS" --service-id "$$(hostname)_$$(od -An -N4 -tx4 /dev/urandom | tr -d ' ')"
    stop_signal: SIGTERM
    stop_grace_period: 30s
    restart: on-failure
