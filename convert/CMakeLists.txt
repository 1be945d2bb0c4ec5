# hexconform_convert: the conversion templates and the whole-mesh conversion.
add_library(hexconform_convert STATIC
  hex_template.cpp
  template_construction.cpp
  optimise_nodes.cpp
  template_quality.cpp
)
target_include_directories(hexconform_convert PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(hexconform_convert PUBLIC hexconform_core Eigen3::Eigen)
