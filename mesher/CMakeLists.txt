# hexconform_mesher: closed STL surface -> prepared surface -> lattice points -> TetGen tets ->
# recombined non-conformal hex-dominant mesh, and the pipeline that runs these stages and the
# conversion. CGAL is used only inside the .cpp files that need it (it is slow to compile).
find_package(CGAL REQUIRED)
find_package(TBB REQUIRED)

add_library(hexconform_mesher STATIC
  prepare_surface.cpp
  surface_distance.cpp
  triangle_search.cpp
  mesh_size.cpp
  place_points.cpp
  lattice_frame.cpp
  grid_planar_faces.cpp
  tetrahedralize.cpp
  stage_progress.cpp
  fit_boundary.cpp
  improve_nodes.cpp
  optimise_patches.cpp
  peel_slivers.cpp
  split_edges.cpp
  pillow_boundary.cpp
  flip_tets.cpp
  collapse_edges.cpp
  mesh_pipeline.cpp
  tet_adjacency.cpp
  recombine.cpp
  recombine_hexes.cpp
  recombine_prisms.cpp
  recombine_prism_pairs.cpp
  recombine_candidate.cpp
  recombine_state.cpp
  enforce_requirements.cpp
  hexdom_requirements.cpp
  sample_tet_meshes.cpp
)
target_include_directories(hexconform_mesher PUBLIC ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(hexconform_mesher PUBLIC hexconform_core hexconform_convert
  PRIVATE CGAL::CGAL tetgen::tetgen TBB::tbb)
