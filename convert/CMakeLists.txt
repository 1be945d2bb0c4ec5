# The conformal conversion (paper sections 3-5): input checks and legalisation, pyramid split,
# face patterns, prism chains, subdivision with the hex templates, smoothing, report.
find_package(TBB REQUIRED)
add_library(hexconform_convert STATIC
  work_mesh.cpp
  split_pyramids.cpp
  assign_face_patterns.cpp
  check_input_requirements.cpp
  prism_chains.cpp
  shared_nodes.cpp
  apply_templates.cpp
  subdivide_cells.cpp
  smooth_interior.cpp
  convert_report.cpp
  convert_mesh.cpp
)
target_include_directories(hexconform_convert PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(hexconform_convert PUBLIC hexconform_core PRIVATE TBB::tbb)
