# libFuzzer targets for the readers (HEXCONFORM_FUZZ=ON, CXX=clang++). Only the sources the
# readers need are rebuilt, instrumented with fuzzer-no-link + ASan + UBSan; bench/fuzz.sh runs them.
set(HC_FUZZ_FLAGS -fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer -g)
set(src ${PROJECT_SOURCE_DIR}/src)
add_library(hexconform_fuzz_io STATIC
  ${src}/util/error.cpp ${src}/util/atomic_file.cpp
  ${src}/mesh/mesh.cpp ${src}/mesh/topology.cpp ${src}/mesh/geometry.cpp ${src}/mesh/validate_references.cpp
  ${src}/io/text_reader.cpp ${src}/io/read_support.cpp ${src}/io/mesh_io.cpp ${src}/io/stl.cpp
  ${src}/io/msh.cpp ${src}/io/vtk.cpp ${src}/io/abaqus.cpp ${src}/io/medit.cpp)
target_include_directories(hexconform_fuzz_io PUBLIC ${src})
target_compile_options(hexconform_fuzz_io PRIVATE ${HC_FUZZ_FLAGS})
find_package(ZLIB REQUIRED)
target_link_libraries(hexconform_fuzz_io PUBLIC fmt::fmt nlohmann_json::nlohmann_json Eigen3::Eigen Threads::Threads ZLIB::ZLIB)
foreach(r stl msh vtu vtk inp medit)
  add_executable(fuzz_${r} fuzz_${r}.cpp)
  target_compile_options(fuzz_${r} PRIVATE ${HC_FUZZ_FLAGS})
  target_link_options(fuzz_${r} PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_libraries(fuzz_${r} PRIVATE hexconform_fuzz_io)
  list(APPEND HC_FUZZ_TARGETS fuzz_${r})
endforeach()
add_custom_target(fuzzers DEPENDS ${HC_FUZZ_TARGETS})
add_executable(fuzz_seeds fuzz_seeds.cpp)
target_compile_options(fuzz_seeds PRIVATE ${HC_FUZZ_FLAGS})
target_link_options(fuzz_seeds PRIVATE -fsanitize=address,undefined)
target_link_libraries(fuzz_seeds PRIVATE hexconform_fuzz_io)
add_dependencies(fuzzers fuzz_seeds)
