#include "objrec/dds/xcdr1_guard.hpp"

#include "objrec/dds/dds.hpp"

#include <dds/ddsi/ddsi_serdata.h>
#include <dds/ddsi/ddsi_serdata_default.h>
#include <dds/ddsi/ddsi_sertype.h>
#include <dds/ddsi/q_radmin.h>

#include <spdlog/spdlog.h>

#include <atomic>
#include <cstdlib>
#include <cstring>
#include <new>

namespace objrec::dds {

namespace {

std::atomic<std::uint64_t> g_refused{0};

// Logged on the 1st, 2nd, 4th, 8th ... refusal: a flood of bad samples cannot flood the log.
void noteRefused(const ddsi_sertype* type, const std::uint8_t* header) {
  const std::uint64_t n = ++g_refused;
  if ((n & (n - 1)) == 0)
    spdlog::warn("dropped a received {} sample with encapsulation 0x{:02x}{:02x}: only plain CDR (XCDR1, 0x0000 / "
                 "0x0001) is accepted, as ROS 2 and objrec send it ({} dropped so far)",
                 type->type_name, header[0], header[1], n);
}

// The guarded sertype: a copy of the topic's default sertype with its own copy of the type description, so that
// it owns everything it frees. Freeing it must not unref the default sertype: Cyclone frees a registered
// sertype with its sertype lock held, and that unref would take the lock again.
struct GuardedSertype {
  ddsi_sertype_default st;  // first: Cyclone's code takes a GuardedSertype for a ddsi_sertype_default
};

template <class T>
T* copyOf(const T* p, std::size_t n) {
  if (!p || n == 0) return nullptr;
  auto* q = static_cast<T*>(std::malloc(n * sizeof(T)));
  if (!q) throw std::bad_alloc();
  std::memcpy(q, p, n * sizeof(T));
  return q;
}

// One guarded copy of each of Cyclone's two serdata op tables for XCDR1 types (keyed, keyless).
template <int Keyless>
struct GuardedOps {
  static const ddsi_serdata_ops& original() { return Keyless ? ddsi_serdata_ops_cdr_nokey : ddsi_serdata_ops_cdr; }

  static ddsi_serdata* fromSer(const ddsi_sertype* type, ddsi_serdata_kind kind, const nn_rdata* fragchain, size_t size) {
    // The header is in the first fragment (Cyclone relies on that too); a shorter sample is Cyclone's to refuse.
    if (fragchain->maxp1 >= 4) {
      const auto* header = reinterpret_cast<const std::uint8_t*>(
          NN_RMSG_PAYLOADOFF(fragchain->rmsg, NN_RDATA_PAYLOAD_OFF(fragchain)));
      if (!isXcdr1Encapsulation(header)) {
        noteRefused(type, header);
        return nullptr;
      }
    }
    return original().from_ser(type, kind, fragchain, size);
  }

  static ddsi_serdata* fromSerIov(const ddsi_sertype* type, ddsi_serdata_kind kind, ddsrt_msg_iovlen_t niov,
                                  const ddsrt_iovec_t* iov, size_t size) {
    if (niov >= 1 && iov[0].iov_len >= 4) {
      const auto* header = static_cast<const std::uint8_t*>(iov[0].iov_base);
      if (!isXcdr1Encapsulation(header)) {
        noteRefused(type, header);
        return nullptr;
      }
    }
    return original().from_ser_iov(type, kind, niov, iov, size);
  }

  static const ddsi_serdata_ops& ops() {
    static const ddsi_serdata_ops table = [] {
      ddsi_serdata_ops t = original();
      t.from_ser = &fromSer;
      t.from_ser_iov = &fromSerIov;
      return t;
    }();
    return table;
  }
};

void freeGuarded(ddsi_sertype* tp) {
  auto* g = reinterpret_cast<GuardedSertype*>(tp);
  std::free(g->st.type.keys.keys);
  std::free(g->st.type.ops.ops);
  std::free(g->st.type.typeinfo_ser.data);
  std::free(g->st.type.typemap_ser.data);
  ddsi_sertype_fini(&g->st.c);
  delete g;
}

const ddsi_sertype_ops& guardedSertypeOps() {
  static const ddsi_sertype_ops table = [] {
    ddsi_sertype_ops t = ddsi_sertype_ops_default;
    t.free = &freeGuarded;
    t.derive_sertype = nullptr;  // a writer of such a topic writes XCDR1 with this sertype
    return t;
  }();
  return table;
}

// The default sertype Cyclone made for `topic`. Cyclone 0.10 has no call that returns it, so a zero sample goes
// from a writer to a reader of this participant in a partition of their own, and the serdata taken from the
// reader names its type. The partition is one no other reader is in (instancePartition never makes a '#') and
// one that the service's DDS Security permissions allow (objrec.instance.*, scripts/make-security.sh).
const ddsi_sertype* defaultSertype(dds_entity_t participant, dds_entity_t topic, const dds_topic_descriptor_t* desc,
                                   const std::string& name) {
  Qos pq;
  pq.partition("objrec.instance.#xcdr1-guard");
  const Entity pub(check(dds_create_publisher(participant, pq.get(), nullptr), "dds_create_publisher", name));
  const Entity sub(check(dds_create_subscriber(participant, pq.get(), nullptr), "dds_create_subscriber", name));
  Qos q;
  q.reliable().keepLast(1);
  const Entity wr(check(dds_create_writer(pub.get(), topic, q.get(), nullptr), "dds_create_writer", name));
  const Entity rd(check(dds_create_reader(sub.get(), topic, q.get(), nullptr), "dds_create_reader", name));
  void* zero = dds_alloc(desc->m_size);
  const dds_return_t rc = dds_write(wr.get(), zero);
  dds_sample_free(zero, desc, DDS_FREE_ALL);
  check(rc, "dds_write", name + " (the guard's local sample)");
  ddsi_serdata* sd = nullptr;
  dds_sample_info_t info;
  if (check(dds_takecdr(rd.get(), &sd, 1, &info, DDS_ANY_STATE), "dds_takecdr", name) != 1)
    throw DdsError("dds_takecdr", DDS_RETCODE_ERROR, name + ": the guard's local sample did not arrive");
  const ddsi_sertype* type = ddsi_sertype_ref(sd->type);
  ddsi_serdata_unref(sd);
  return type;
}

}  // namespace

dds_entity_t createXcdr1OnlyTopic(dds_entity_t participant, const dds_topic_descriptor_t* desc, const std::string& name) {
  // The plain topic first: Cyclone builds and registers the default sertype, which the guarded one copies.
  const dds_entity_t plain = check(dds_create_topic(participant, desc, name.c_str(), nullptr, nullptr), "dds_create_topic", name);
  const ddsi_sertype* base = nullptr;
  try {
    base = defaultSertype(participant, plain, desc, name);
  } catch (const DdsError& e) {
    if (e.retcode() != DDS_RETCODE_NOT_ALLOWED_BY_SECURITY) {
      dds_delete(plain);
      throw;
    }
    // Permissions made before the instance partitions: only authenticated, permitted participants can write here.
    spdlog::warn("{}: the DDS Security permissions do not allow the guard's local writer ({}); the topic accepts "
                 "any encoding (re-make the permissions with scripts/make-security.sh)",
                 name, e.what());
    return plain;
  }
  const ddsi_serdata_ops* ops = nullptr;
  if (base->serdata_ops == &ddsi_serdata_ops_cdr)
    ops = &GuardedOps<0>::ops();
  else if (base->serdata_ops == &ddsi_serdata_ops_cdr_nokey)
    ops = &GuardedOps<1>::ops();
  else {
    ddsi_sertype_unref(const_cast<ddsi_sertype*>(base));
    dds_delete(plain);
    throw DdsError("dds_create_topic_sertype", DDS_RETCODE_BAD_PARAMETER,
                   name + ": type " + desc->m_typename + " is not an XCDR1 type, so its samples cannot be restricted to XCDR1");
  }
  auto* g = new GuardedSertype;
  std::memcpy(&g->st, base, sizeof g->st);  // encoding, the domain's serdata pool, the type description
  const ddsi_sertype_default_desc& d = reinterpret_cast<const ddsi_sertype_default*>(base)->type;
  g->st.type.keys.keys = copyOf(d.keys.keys, d.keys.nkeys);
  g->st.type.ops.ops = copyOf(d.ops.ops, d.ops.nops);
  g->st.type.typeinfo_ser.data = copyOf(d.typeinfo_ser.data, d.typeinfo_ser.sz);
  g->st.type.typemap_ser.data = copyOf(d.typemap_ser.data, d.typemap_ser.sz);
  ddsi_sertype_init(&g->st.c, base->type_name, &guardedSertypeOps(), ops, base->typekind_no_key);
  g->st.c.request_keyhash = base->request_keyhash;
  g->st.c.fixed_size = base->fixed_size;
  g->st.c.allowed_data_representation = base->allowed_data_representation;  // the QoS must match the plain topic's
  ddsi_sertype_unref(const_cast<ddsi_sertype*>(base));  // the plain topic still holds it
  ddsi_sertype* st = &g->st.c;
  // Takes over `st` (Cyclone frees it through freeGuarded, also when it uses an equal one registered before).
  const dds_return_t topic = dds_create_topic_sertype(participant, name.c_str(), &st, nullptr, nullptr, nullptr);
  if (topic < 0) freeGuarded(st);
  dds_delete(plain);  // the guarded topic keeps the DDS topic alive; it needs nothing of `base`
  check(topic, "dds_create_topic_sertype", name);
  if (st->serdata_ops != ops) {
    dds_delete(topic);
    throw DdsError("dds_create_topic_sertype", DDS_RETCODE_ERROR, name + ": Cyclone kept the unguarded sertype");
  }
  return topic;
}

std::uint64_t refusedNonXcdr1Samples() { return g_refused.load(); }

}  // namespace objrec::dds
