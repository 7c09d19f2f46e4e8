cmake_minimum_required(VERSION 3.25)
project(vgm VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
# Position-independent code throughout, so the static libraries can also go into modules.
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "" FORCE)
endif()

option(VGM_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(VGM_BUILD_TESTS "Build the tests" ON)
option(VGM_BUILD_BENCHMARKS "Build the Google Benchmark programs" ON)
option(VGM_FUZZ "Build tests/fuzz's targets as libFuzzer programs (clang; deploy/fuzz.sh)" OFF)
option(VGM_WERROR "Warnings are errors (off only for another compiler's build: deploy/fuzz.sh)" ON)
option(VGM_FULL_DEBUG_INFO "Full debug information in RelWithDebInfo builds (default: line tables)"
       OFF)

# Warnings are errors for vgm's own code; third-party headers are included as SYSTEM.
set(VGM_WARNINGS -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor -Wold-style-cast
    -Wcast-align -Woverloaded-virtual -Wconversion -Wno-sign-conversion)
if(VGM_WERROR)
  list(APPEND VGM_WARNINGS -Werror)
endif()
if(NOT VGM_FULL_DEBUG_INFO)
  # Line tables only (after CMake's -g, so it wins): backtraces and sanitizer reports keep file
  # and line, and a build takes about a third less time. A debugger wants VGM_FULL_DEBUG_INFO.
  add_compile_options($<$<CONFIG:RelWithDebInfo>:-g1>)
endif()
if(VGM_SANITIZE)
  # Under ASan, Eigen switches to its own aligned malloc (it checks __SANITIZE_ADDRESS__), while
  # Debian's libceres was built without: a matrix Ceres frees would then come from the other
  # allocator. glibc's malloc is 16-byte aligned, which is all Eigen needs without AVX.
  add_compile_definitions(EIGEN_MALLOC_ALREADY_ALIGNED=1)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer
                      -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(Ceres REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs videoio)
find_package(Protobuf REQUIRED)
find_package(PkgConfig REQUIRED)
# Debian ships gRPC's pkg-config files; its CMake package files are incomplete on Debian 12.
pkg_check_modules(GRPCPP REQUIRED IMPORTED_TARGET grpc++)
pkg_check_modules(SODIUM REQUIRED IMPORTED_TARGET libsodium)
pkg_check_modules(MODBUS REQUIRED IMPORTED_TARGET libmodbus)
pkg_check_modules(SQLITE3 REQUIRED IMPORTED_TARGET sqlite3)
pkg_check_modules(PNG REQUIRED IMPORTED_TARGET libpng)
find_program(PROTOC protoc REQUIRED)
find_program(GRPC_CPP_PLUGIN grpc_cpp_plugin REQUIRED)
# Small processes: link only the shared libraries a binary really uses.
add_link_options(LINKER:--as-needed)

# vgm_add_warnings(target): the project's warning set.
function(vgm_add_warnings target)
  target_compile_options(${target} PRIVATE ${VGM_WARNINGS})
endfunction()

add_subdirectory(core)
add_subdirectory(proto)
add_subdirectory(storage)
add_subdirectory(hw)
add_subdirectory(rover_daemon)
add_subdirectory(server)
add_subdirectory(ground_client)
add_subdirectory(tools/vgm)

# `cmake --install build` (prefix /usr/local by default): the layout deploy/systemd's units and
# docs/deployment.md assume.
install(TARGETS vgm-roverd vgm-groundd vgm-testbed vgm vgmctl vgm-review RUNTIME DESTINATION bin)
install(DIRECTORY data/ DESTINATION share/vgm/data)
install(DIRECTORY docs/ DESTINATION share/doc/vgm)
install(DIRECTORY deploy/systemd/ DESTINATION share/vgm/systemd)

if(VGM_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()
if(VGM_BUILD_BENCHMARKS)
  add_subdirectory(tests/bench)
endif()
