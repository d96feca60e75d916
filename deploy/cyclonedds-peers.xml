<!-- objrec on a network without multicast: discovery by unicast to the listed hosts (docs/deployment.md).
     Give it to every objrec program with CYCLONEDDS_URI=file:///etc/objrec/cyclonedds-peers.xml; it is applied
     after objrec's own settings. List every host that runs an objrec-service or a client, this one included. -->
<CycloneDDS>
  <Domain Id="any">
    <General>
      <AllowMulticast>false</AllowMulticast>
    </General>
    <Discovery>
      <!-- each participant on a host takes the first free index; peers are probed on the ports of 0..20 -->
      <ParticipantIndex>auto</ParticipantIndex>
      <MaxAutoParticipantIndex>20</MaxAutoParticipantIndex>
      <Peers>
        <Peer address="10.0.0.11"/>
        <Peer address="10.0.0.12"/>
        <Peer address="10.0.0.13"/>
      </Peers>
    </Discovery>
  </Domain>
</CycloneDDS>
