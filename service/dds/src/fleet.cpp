#include "objrec/dds/fleet.hpp"

#include "objrec/error.hpp"

#include <algorithm>
#include <cstdlib>
#include <limits>

namespace objrec::dds::fleet {

namespace {
std::string partitionSafe(const std::string& service_id) {
  std::string out;
  for (char c : service_id) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' || c == '.' ||
                    c == ':' || c == '-';
    out += ok ? c : '_';
  }
  return out;
}
}  // namespace

std::string instancePartition(const std::string& service_id) { return "objrec.instance." + partitionSafe(service_id); }

std::string Shard::str() const { return sharded() ? std::to_string(index) + "/" + std::to_string(count) : ""; }

Shard parseShard(const std::string& text) {
  if (text.empty()) return {};
  const auto bad = [&] {
    return Error(ErrorCode::InvalidInput, "shard '" + text + "' must be K/N with 1 <= K <= N <= 4096 (e.g. 2/4), or empty for the whole database");
  };
  const std::size_t slash = text.find('/');
  if (slash == std::string::npos || slash == 0 || slash + 1 >= text.size()) throw bad();
  const std::string k = text.substr(0, slash), n = text.substr(slash + 1);
  for (const std::string* part : {&k, &n})
    if (part->size() > 4 || part->find_first_not_of("0123456789") != std::string::npos) throw bad();
  Shard s;
  s.index = std::uint32_t(std::strtoul(k.c_str(), nullptr, 10));
  s.count = std::uint32_t(std::strtoul(n.c_str(), nullptr, 10));
  if (s.index < 1 || s.count < 1 || s.index > s.count || s.count > 4096) throw bad();
  return s;
}

std::string shardPartition(const Shard& shard, const std::string& service_id) {
  return "objrec.shard." + std::to_string(shard.index) + ".of." + std::to_string(shard.count) + "." + partitionSafe(service_id);
}

Member memberOf(const ServiceStatus& s, std::int64_t status_writer, Clock::time_point seen) {
  Member m;
  m.service_id = s.service_id;
  m.workers = s.workers;
  m.queue_capacity = s.queue_capacity;
  m.queue_depth = s.queue_depth;
  m.in_flight = s.in_flight;
  m.catalogue_version = s.catalogue_version;
  m.uptime_s = s.uptime_s;
  m.status_writer = status_writer;
  m.seen = seen;
  return m;
}

double Member::load() const { return double(queue_depth + in_flight) / double(std::max<std::uint32_t>(1, workers)); }

void MemberTable::update(Member m) {
  const std::string id = m.service_id;
  members_[id] = std::move(m);
}

void MemberTable::keepWriters(const std::set<std::int64_t>& alive_writers) {
  for (auto it = members_.begin(); it != members_.end();)
    it = alive_writers.count(it->second.status_writer) ? std::next(it) : members_.erase(it);
}

std::vector<std::string> MemberTable::expire(Clock::time_point now, std::chrono::milliseconds timeout) {
  std::vector<std::string> gone;
  for (auto it = members_.begin(); it != members_.end();) {
    if (now - it->second.seen > timeout) {
      gone.push_back(it->first);
      it = members_.erase(it);
    } else {
      ++it;
    }
  }
  return gone;
}

const Member* MemberTable::find(const std::string& id) const {
  auto it = members_.find(id);
  return it == members_.end() ? nullptr : &it->second;
}

std::vector<Member> MemberTable::live() const {
  std::vector<Member> out;
  for (const auto& [id, m] : members_) out.push_back(m);
  return out;
}

std::optional<std::string> defaultPathHolder(const std::vector<std::string>& ids) {
  if (ids.empty()) return std::nullopt;
  return *std::min_element(ids.begin(), ids.end());
}

namespace {
// FNV-1a, 64 bit: stable across runs and builds (std::hash is not specified).
std::uint64_t fnv1a(const std::string& s) {
  std::uint64_t h = 1469598103934665603ull;
  for (unsigned char c : s) h = (h ^ c) * 1099511628211ull;
  return h;
}
}  // namespace

std::optional<std::string> pickMember(const std::vector<Member>& live, const std::map<std::string, int>& outstanding,
                                      const std::set<std::string>& exclude, const std::string& tie_salt) {
  const Member* best = nullptr;
  double best_load = std::numeric_limits<double>::infinity();
  std::uint64_t best_rank = 0;
  for (const Member& m : live) {
    if (exclude.count(m.service_id)) continue;
    auto it = outstanding.find(m.service_id);
    const double mine = it == outstanding.end() ? 0.0 : double(it->second);
    const double load = m.load() + mine / double(std::max<std::uint32_t>(1, m.workers));
    const std::uint64_t rank = fnv1a(tie_salt + m.service_id);
    const bool better = !best || load < best_load ||
                        (load == best_load && (rank < best_rank || (rank == best_rank && m.service_id < best->service_id)));
    if (better) {
      best = &m;
      best_load = load;
      best_rank = rank;
    }
  }
  if (!best) return std::nullopt;
  return best->service_id;
}

bool SeenRequests::firstTime(const std::string& client_id, const std::string& request_id) {
  std::string key = client_id;
  key += '\n';
  key += request_id;
  if (set_.count(key)) return false;
  set_.insert(key);
  order_.push_back(std::move(key));
  while (order_.size() > capacity_) {
    set_.erase(order_.front());
    order_.pop_front();
  }
  return true;
}

}  // namespace objrec::dds::fleet
