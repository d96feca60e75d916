// The catalogue of a running objrec-service (objrec/catalogue.hpp's interface over objrec::Client): changes are
// enrolment requests, which the service applies with its LocalCatalogue calls before it replies; list and show
// read the service's catalogue topic. What the reply and the topic do not carry is std::nullopt (see the result
// structs). add-primitive is refused: it works on a database file only.
#pragma once

#include "objrec/catalogue.hpp"
#include "objrec/client.hpp"

#include <chrono>

namespace objrec {

class RemoteCatalogue : public Catalogue {
 public:
  /// Keeps a reference to `client`. `timeout`: how long a change may take until its reply; `catalogue_wait`: how
  /// long list and show wait for the catalogue topic the first time.
  RemoteCatalogue(Client& client, std::chrono::milliseconds timeout, std::chrono::milliseconds catalogue_wait);

  AddedView addView(const AddViewAct& act) override;
  /// `dir` is a path on the service's host, sent as given; `progress` is not called (the service logs it).
  ImportedDataset importDataset(const std::string& dir, const ImportOptions& options,
                                const ImportProgressFn& progress = {}) override;
  /// catalogue_version: the newest of the objects' samples and the service's status. A removal shows in the
  /// status only (once a second), so right after one the version may trail it by up to a second.
  CatalogueList list() override;
  ShownObject show(const std::string& object, const std::string& view = "") override;
  Removal remove(const std::string& object, const std::string& view = "") override;
  /// Throws Error(InvalidInput): a primitive is enrolled into the service's file with a LocalCatalogue.
  AddedPrimitive addPrimitive(const std::string& object, const Primitive& primitive, bool replace) override;

 private:
  Client& client_;
  std::chrono::milliseconds timeout_, catalogue_wait_;
};

}  // namespace objrec
