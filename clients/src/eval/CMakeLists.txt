# objrec_eval: the engine of objrec-eval (dataset reading, matching, open-set metrics, symmetry-aware pose
# errors, the seed's occlusion generator, predictions CSV, report JSON, plots). It needs only objrec_core's
# cloud I/O: the recogniser is passed in as a callable, so the library builds and is tested without it.
# Added from clients/CMakeLists.txt with `add_subdirectory(src/eval)`.
add_library(objrec_eval
  dataset.cpp
  evaluate.cpp
  geometry.cpp
  metrics.cpp
  occlusion.cpp
  outputs.cpp
  plots.cpp
  records.cpp
  report.cpp
)
target_include_directories(objrec_eval PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/../../include)
target_link_libraries(objrec_eval
  PUBLIC objrec_core Eigen3::Eigen nlohmann_json::nlohmann_json
  PRIVATE ${OpenCV_LIBS})
target_include_directories(objrec_eval SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})

# objrec-eval: the command-line tool (database -> library -> Recognizer -> runEvaluation). Needs the model
# database and the tools' common code from clients/CMakeLists.txt.
if(TARGET objrec_model_db AND TARGET objrec_cli_common)
  add_executable(objrec-eval eval_main.cpp eval_images.cpp)
  target_link_libraries(objrec-eval PRIVATE objrec_eval objrec_model_db objrec_cli_common spdlog::spdlog)
  # --images: the underwater image datasets of issue 11, scored by objrec_underwater.
  target_link_libraries(objrec-eval PRIVATE objrec_underwater)
  # --images Table 4: the stereo cylinder of each pipe (service/stereo's matcher, the fits and PCL's reference).
  target_link_libraries(objrec-eval PRIVATE objrec_underwater_stereo objrec_stereo)
endif()

# objrec-fit-acceptance: fits the acceptance model's coefficients to objrec-eval --evidence files.
if(TARGET objrec_cli_common)
  add_executable(objrec-fit-acceptance fit_acceptance_main.cpp)
  target_link_libraries(objrec-fit-acceptance PRIVATE objrec_core objrec_cli_common)
endif()
