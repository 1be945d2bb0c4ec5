# The core library: mesh model, topology, file formats, quality and checking.
add_library(hexconform_core STATIC
  util/error.cpp
  util/atomic_file.cpp
  util/huge_pages.cpp
  mesh/mesh.cpp
  mesh/topology.cpp
  mesh/geometry.cpp
  mesh/validate_references.cpp
  quality/mesh_quality.cpp
  check/check_mesh.cpp
  io/text_reader.cpp
  io/read_support.cpp
  io/mesh_io.cpp
  io/stl.cpp
  io/msh.cpp
  io/vtk.cpp
  io/abaqus.cpp
  io/medit.cpp
  mesh/surface_projector.cpp
  mesh/make_quadratic.cpp
  mesh/quadratic_jacobian.cpp
  mesh/boundary_patches.cpp
  mesh/face_loads.cpp
  io/fe_analysis.cpp
  io/abaqus_deck.cpp
)
target_include_directories(hexconform_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
find_package(ZLIB REQUIRED)  # compressed .vtu input
target_link_libraries(hexconform_core PUBLIC fmt::fmt nlohmann_json::nlohmann_json Eigen3::Eigen Threads::Threads)
target_link_libraries(hexconform_core PRIVATE ZLIB::ZLIB)
