// ReplyWriters::get -- kept out of the class body so that the header reads as the contract.
#pragma once

#include <spdlog/spdlog.h>

#include <atomic>

namespace objrec::service {

template <class T>
std::shared_ptr<typename ReplyWriters<T>::Entry> ReplyWriters<T>::get(const std::string& client_id) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (auto it = clients_.find(client_id); it != clients_.end()) return it->second;
  if (!dds::topics::validClientId(client_id)) {
    spdlog::warn("event=bad_client_id client_id='{}': not 1..64 characters of [A-Za-z0-9_], no reply possible", client_id);
    return nullptr;
  }
  if (clients_.size() >= max_clients_) {
    spdlog::error("event=too_many_clients client_id={} limit={}: no reply writer created", client_id, max_clients_);
    return nullptr;
  }
  auto e = std::make_shared<Entry>();
  e->topic = dds::Topic<T>(participant_, prefix_ + client_id);
  dds::Qos q;
  dds::topics::replyWriterQos(q);
  e->writer = dds::Writer<T>(participant_, e->topic, q);
  e->last_used_ns.store(nowNs());
  clients_.emplace(client_id, e);
  spdlog::debug("event=reply_writer topic={}{}", prefix_, client_id);
  return e;
}

}  // namespace objrec::service
