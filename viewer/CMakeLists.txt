# hexconform_viewer: the GLFW/OpenGL viewer (hexconform view, hexconform mesh --view).
# Added by the top CMakeLists only when glfw3 and OpenGL are found; nothing in src/, mesher/ or
# convert/ depends on it.
find_package(ZLIB REQUIRED)
add_library(hexconform_viewer STATIC
  png_write.cpp
  bitmap_font.cpp
  visible_faces.cpp
  element_filter.cpp
  colour_map.cpp
  view_scene.cpp
  render_frame.cpp
  view_mesh.cpp
)
target_include_directories(hexconform_viewer PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(hexconform_viewer PUBLIC hexconform_core PRIVATE glfw OpenGL::GL ZLIB::ZLIB)
