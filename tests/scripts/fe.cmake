# The CalculiX tests build TetGen meshes of their own (the peer in the cantilever comparison).
if(TARGET test_fe_ccx)
  target_link_libraries(test_fe_ccx PRIVATE tetgen::tetgen)
endif()
