# hexconform_convert: the conversion templates and the whole-mesh conversion (paper sections 3-5):
# input checks and legalisation, pyramid split, face patterns, prism chains, subdivision with the
# hex templates, smoothing, report.
find_package(TBB REQUIRED)
add_library(hexconform_convert STATIC
  hex_template.cpp
  template_construction.cpp
  optimise_nodes.cpp
  template_quality.cpp
  work_mesh.cpp
  element_measures.cpp
  split_tet.cpp
  split_pyramids.cpp
  assign_face_patterns.cpp
  check_input_requirements.cpp
  prism_chains.cpp
  shared_nodes.cpp
  apply_templates.cpp
  subdivide_cells.cpp
  suppress_caps.cpp
  smooth_interior.cpp
  convert_report.cpp
  convert_mesh.cpp
)
target_include_directories(hexconform_convert PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(hexconform_convert PUBLIC hexconform_core Eigen3::Eigen PRIVATE TBB::tbb)
