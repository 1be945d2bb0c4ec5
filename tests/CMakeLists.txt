# Every tests/test_*.cpp is one GoogleTest executable, linked with every project library.
# The tests know where the CLI and the samples are through compile definitions.
include(GoogleTest)
set(HC_TEST_LIBS hexconform_core)
foreach(lib hexconform_mesher hexconform_convert hexconform_viewer)
  if(TARGET ${lib})
    list(APPEND HC_TEST_LIBS ${lib})
  endif()
endforeach()

file(GLOB HC_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
foreach(src ${HC_TEST_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE ${HC_TEST_LIBS} GTest::gtest_main GTest::gmock)
  target_compile_definitions(${name} PRIVATE
    HC_EXE="$<TARGET_FILE:hexconform>"
    HC_SAMPLES="${PROJECT_SOURCE_DIR}/samples"
    HC_TEST_TMP="${CMAKE_CURRENT_BINARY_DIR}/tmp")
  if(TARGET hexconform_viewer)
    target_compile_definitions(${name} PRIVATE HEXCONFORM_HAVE_VIEWER=1)
  endif()
  add_dependencies(${name} hexconform)
  # Instrumented code runs several times slower: the sample pipelines need longer there.
  if(HEXCONFORM_SANITIZE)
    set(props TIMEOUT 3600)
  else()
    set(props TIMEOUT 900)
  endif()
  if(HEXCONFORM_SANITIZE AND name STREQUAL "test_viewer")
    # Mesa's GL driver is dlopen'ed by GLX and closed again before exit: LeakSanitizer then
    # reports its 4 x 56 bytes in an unnamed module that no suppression can match. Memory errors
    # are still caught (ASan itself stays on); only the leak report is off for the viewer tests.
    list(APPEND props ENVIRONMENT "ASAN_OPTIONS=detect_leaks=0:abort_on_error=1")
  endif()
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES ${props})
endforeach()
file(MAKE_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/tmp)
# The viewer's interactive test sends key presses to its window through Xlib.
find_package(X11 QUIET)
if(TARGET test_viewer AND TARGET hexconform_viewer AND X11_FOUND)
  target_link_libraries(test_viewer PRIVATE X11::X11)
  target_compile_definitions(test_viewer PRIVATE HC_HAVE_X11=1)
endif()

# Script tests (outside readers, CLI contracts) live in tests/scripts/*.cmake.inc, one per topic.
file(GLOB HC_SCRIPT_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/scripts/*.cmake)
foreach(inc ${HC_SCRIPT_TESTS})
  include(${inc})
endforeach()
