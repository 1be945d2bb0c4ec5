# hexconform_mesher: STL -> non-conformal hex-dominant mesh (surface preparation, vertex placement,
# TetGen, recombination).
add_library(hexconform_mesher STATIC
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
target_include_directories(hexconform_mesher PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(hexconform_mesher PUBLIC hexconform_core PRIVATE tetgen::tetgen)
