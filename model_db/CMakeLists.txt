# objrec_model_db: the model database storage layer (one SQLite file in WAL mode). See include/objrec/model_db.hpp.
# It links objrec_core only for the shared types (ModelViewData, OrientedPoints, Error); no PCL here.
add_library(objrec_model_db
  src/sqlite.cpp     # RAII wrapper over the SQLite C API
  src/schema.cpp     # schema SQL, versions, migrations, checks at open
  src/model_db.cpp   # the store: objects, views, descriptors
  src/enrolment.cpp  # building, registering, importing and re-indexing views (include/objrec/enrolment.hpp)
  src/catalogue.cpp  # the catalogue's acts on a file: LocalCatalogue (include/objrec/catalogue.hpp)
)
target_include_directories(objrec_model_db
  PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(objrec_model_db
  PUBLIC objrec_core
  PRIVATE SQLite::SQLite3 nlohmann_json::nlohmann_json)
target_compile_definitions(objrec_model_db PRIVATE OBJREC_VERSION="${PROJECT_VERSION}")
