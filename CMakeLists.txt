cmake_minimum_required(VERSION 3.20)
project(quamo VERSION 0.2.0 LANGUAGES C)

# quamo: QuaMo human-motion filter and a ZeroMQ/protobuf-c middleware around it.
# Layout: src/<area>/*.c form libquamo, one static library per floor; nodes/*.c and tools/*.c
# are thin main()s, each built as build/bin/quamo-<file name>; tests/test_*.c are one ctest each.

set(CMAKE_C_STANDARD 11)
set(CMAKE_C_STANDARD_REQUIRED ON)
set(CMAKE_C_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_C_FLAGS_RELWITHDEBINFO "-O2 -g")

option(QUAMO_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(QUAMO_WERROR "Treat warnings as errors (CI turns this on)" OFF)
option(QUAMO_FUZZ "Build the libFuzzer targets of tests/fuzz/ (clang; docs/fuzzing.md)" OFF)

set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
add_compile_options(-Wall -Wextra -D_POSIX_C_SOURCE=200809L -D_DEFAULT_SOURCE)
# __FILE__ (asserts, e.g. in the generated protobuf-c code) relative: no source or build path
# in the installed library and tools (tests/test_install.sh); the build dir last, it may lie
# inside the source dir
add_compile_options(-fmacro-prefix-map=${CMAKE_SOURCE_DIR}/=
                    -fmacro-prefix-map=${CMAKE_BINARY_DIR}/=)
if(QUAMO_WERROR)
  add_compile_options(-Werror)
endif()
if(QUAMO_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()
if(QUAMO_FUZZ)
  if(NOT CMAKE_C_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "QUAMO_FUZZ needs clang (libFuzzer): -DCMAKE_C_COMPILER=clang")
  endif()
  # everything instrumented for coverage and checked by ASan+UBSan; only the fuzz targets link
  # libFuzzer's main (tools/fuzz.sh builds the "fuzz" target alone)
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer
                      -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(PkgConfig REQUIRED)
pkg_check_modules(ZMQ REQUIRED IMPORTED_TARGET libzmq)
pkg_check_modules(PROTOBUF_C REQUIRED IMPORTED_TARGET libprotobuf-c)
pkg_check_modules(LZ4 REQUIRED IMPORTED_TARGET liblz4)
pkg_check_modules(ZSTD REQUIRED IMPORTED_TARGET libzstd)
pkg_check_modules(ZLIB REQUIRED IMPORTED_TARGET zlib)
pkg_check_modules(OPENBLAS REQUIRED IMPORTED_TARGET openblas)
pkg_check_modules(LIBXML2 REQUIRED IMPORTED_TARGET libxml-2.0)
pkg_check_modules(YAML REQUIRED IMPORTED_TARGET yaml-0.1)
# image sources (src/image): JPEG, PNG, FFmpeg's demuxers/decoders/scaler, and libcamera (C++)
pkg_check_modules(JPEG REQUIRED IMPORTED_TARGET libjpeg)
pkg_check_modules(PNG REQUIRED IMPORTED_TARGET libpng)
pkg_check_modules(FFMPEG REQUIRED IMPORTED_TARGET libavformat libavcodec libswscale libavutil)
pkg_check_modules(LIBCAMERA REQUIRED IMPORTED_TARGET libcamera)
pkg_check_modules(LIBLO REQUIRED IMPORTED_TARGET liblo)
pkg_check_modules(LWS REQUIRED IMPORTED_TARGET libwebsockets) # quamo-bridge (src/bridge)
# strict JSON: quamo-bridge's client ops (src/bridge/foxglove.c), the DeepMimic and AMP files
# (src/mocap/deepmimic.c, ampcsv.c)
pkg_check_modules(JANSSON REQUIRED IMPORTED_TARGET jansson)
find_program(PROTOC_C protoc-c REQUIRED)

# --- protobuf: generated C code and an embedded FileDescriptorSet, build tree only ---
file(GLOB QUAMO_PROTOS CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/proto/*.proto)
set(QUAMO_GEN_DIR ${CMAKE_BINARY_DIR}/gen)
file(MAKE_DIRECTORY ${QUAMO_GEN_DIR}/quamo)
set(QUAMO_GEN_SOURCES)
if(QUAMO_PROTOS)
  foreach(proto ${QUAMO_PROTOS})
    get_filename_component(stem ${proto} NAME_WE)
    list(APPEND QUAMO_GEN_SOURCES ${QUAMO_GEN_DIR}/quamo/${stem}.pb-c.c)
    list(APPEND QUAMO_GEN_HEADERS ${QUAMO_GEN_DIR}/quamo/${stem}.pb-c.h)
  endforeach()
  add_custom_command(
    OUTPUT ${QUAMO_GEN_SOURCES} ${QUAMO_GEN_HEADERS} ${QUAMO_GEN_DIR}/quamo.fds
    COMMAND ${PROTOC_C} --proto_path=${CMAKE_SOURCE_DIR}/proto
            --c_out=${QUAMO_GEN_DIR}/quamo
            --descriptor_set_out=${QUAMO_GEN_DIR}/quamo.fds --include_imports
            ${QUAMO_PROTOS}
    DEPENDS ${QUAMO_PROTOS}
    COMMENT "protoc-c: generating C code and descriptor set from proto/")
  add_custom_command(
    OUTPUT ${QUAMO_GEN_DIR}/descriptor_set.c
    COMMAND ${CMAKE_COMMAND} -DIN=${QUAMO_GEN_DIR}/quamo.fds -DOUT=${QUAMO_GEN_DIR}/descriptor_set.c
            -P ${CMAKE_SOURCE_DIR}/tools/embed_bytes.cmake
    DEPENDS ${QUAMO_GEN_DIR}/quamo.fds ${CMAKE_SOURCE_DIR}/tools/embed_bytes.cmake
    COMMENT "embedding the FileDescriptorSet")
  list(APPEND QUAMO_GEN_SOURCES ${QUAMO_GEN_DIR}/descriptor_set.c)
endif()

# --- the bridge's Foxglove schemas (proto/foxglove from @foxglove/schemas, proto/google's two
#     well-known types): their own C code and descriptor set, for src/bridge only ---
file(GLOB QUAMO_FOX_PROTOS CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/proto/foxglove/*.proto
     ${CMAKE_SOURCE_DIR}/proto/google/protobuf/*.proto)
set(QUAMO_FOX_GEN_DIR ${CMAKE_BINARY_DIR}/gen_foxglove)
set(QUAMO_FOX_GEN_SOURCES ${QUAMO_FOX_GEN_DIR}/foxglove_descriptor_set.c)
set(QUAMO_FOX_GEN_OUTPUTS)
foreach(proto ${QUAMO_FOX_PROTOS})
  file(RELATIVE_PATH rel ${CMAKE_SOURCE_DIR}/proto ${proto})
  string(REGEX REPLACE "\\.proto$" "" stem ${rel})
  list(APPEND QUAMO_FOX_GEN_OUTPUTS ${QUAMO_FOX_GEN_DIR}/${stem}.pb-c.c ${QUAMO_FOX_GEN_DIR}/${stem}.pb-c.h)
  list(APPEND QUAMO_FOX_GEN_SOURCES ${QUAMO_FOX_GEN_DIR}/${stem}.pb-c.c)
endforeach()
file(MAKE_DIRECTORY ${QUAMO_FOX_GEN_DIR})
add_custom_command(
  OUTPUT ${QUAMO_FOX_GEN_OUTPUTS} ${QUAMO_FOX_GEN_DIR}/foxglove.fds
  COMMAND ${PROTOC_C} --proto_path=${CMAKE_SOURCE_DIR}/proto --c_out=${QUAMO_FOX_GEN_DIR}
          --descriptor_set_out=${QUAMO_FOX_GEN_DIR}/foxglove.fds --include_imports ${QUAMO_FOX_PROTOS}
  DEPENDS ${QUAMO_FOX_PROTOS}
  COMMENT "protoc-c: the Foxglove schemas of quamo-bridge")
add_custom_command(
  OUTPUT ${QUAMO_FOX_GEN_DIR}/foxglove_descriptor_set.c
  COMMAND ${CMAKE_COMMAND} -DIN=${QUAMO_FOX_GEN_DIR}/foxglove.fds
          -DOUT=${QUAMO_FOX_GEN_DIR}/foxglove_descriptor_set.c -DNAME=quamo_foxglove_descriptor_set
          -P ${CMAKE_SOURCE_DIR}/tools/embed_bytes.cmake
  DEPENDS ${QUAMO_FOX_GEN_DIR}/foxglove.fds ${CMAKE_SOURCE_DIR}/tools/embed_bytes.cmake
  COMMENT "embedding the Foxglove FileDescriptorSet")

# --- libquamo: one static library per floor (docs/architecture.md "Floors") ---
# Each floor links only the floors it may use, so a call from a lower floor into a higher one
# has no library to resolve it; tools/check_floors.sh checks the include graph and, given this
# build directory, each library's undefined quamo_* symbols (CI and test_floors run it).
# quamo_floor(NAME FOLDERS dir... [FLOORS lower...] [LIBS external...] [SOURCES extra...])
function(quamo_floor name)
  cmake_parse_arguments(F "" "" "FOLDERS;FLOORS;LIBS;SOURCES" ${ARGN})
  set(srcs ${F_SOURCES})
  foreach(dir ${F_FOLDERS})
    file(GLOB dir_srcs CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/src/${dir}/*.c)
    list(APPEND srcs ${dir_srcs})
  endforeach()
  set(floors)
  foreach(floor ${F_FLOORS})
    list(APPEND floors quamo_${floor})
  endforeach()
  add_library(quamo_${name} STATIC ${srcs})
  target_include_directories(quamo_${name} PUBLIC ${CMAKE_SOURCE_DIR}/include
                             PRIVATE ${CMAKE_SOURCE_DIR}/src)
  target_link_libraries(quamo_${name} PUBLIC ${floors} ${F_LIBS})
  # the floors' objects also make libquamo.so (below): position-independent
  set_target_properties(quamo_${name} PROPERTIES POSITION_INDEPENDENT_CODE ON)
  set_property(GLOBAL APPEND PROPERTY QUAMO_FLOOR_TARGETS quamo_${name})
  set_property(GLOBAL APPEND PROPERTY QUAMO_FLOOR_LIBS ${F_LIBS})
  # gcc 12 folds a*b+c into FMA under -ffp-contract=fast (its default for GNU C, off for ISO C11);
  # keep contraction off so results are bit-identical on every x86-64.
  target_compile_options(quamo_${name} PRIVATE -ffp-contract=off)
endfunction()

quamo_floor(common FOLDERS common)                                   # 0
# quamo/version.h: the project() version above, for quamo_version(), --version and embedders
configure_file(${CMAKE_SOURCE_DIR}/include/quamo/version.h.in ${QUAMO_GEN_DIR}/quamo/version.h @ONLY)
target_include_directories(quamo_common PUBLIC ${QUAMO_GEN_DIR})
quamo_floor(math FOLDERS math FLOORS common LIBS m)                  # 1
quamo_floor(yaml FOLDERS yaml FLOORS common LIBS PkgConfig::YAML)     # 1: beside math
quamo_floor(tflite FOLDERS tflite FLOORS common LIBS PkgConfig::OPENBLAS m) # 1: beside math
# the kernels' loops vectorized (-O3: no change to the arithmetic, contraction stays off)
target_compile_options(quamo_tflite PRIVATE -O3)
# 1: image sources; C++ only for the libcamera shim (its one .cpp, C++17 as libcamera needs)
if(CMAKE_C_COMPILER_ID MATCHES "Clang" AND NOT CMAKE_CXX_COMPILER)
  set(CMAKE_CXX_COMPILER clang++) # the same compiler's sanitizer and fuzzer runtimes
endif()
enable_language(CXX)
quamo_floor(image FOLDERS image FLOORS common SOURCES ${CMAKE_SOURCE_DIR}/src/image/libcamera_shim.cpp
            LIBS PkgConfig::JPEG PkgConfig::PNG PkgConfig::FFMPEG PkgConfig::LIBCAMERA m)
set_source_files_properties(${CMAKE_SOURCE_DIR}/src/image/libcamera_shim.cpp PROPERTIES
                            COMPILE_OPTIONS "-std=c++17")
quamo_floor(body FOLDERS body FLOORS math)                           # 2
quamo_floor(mocap FOLDERS mocap FLOORS body LIBS PkgConfig::JANSSON)  # 3
quamo_floor(filter FOLDERS filter FLOORS body)                       # 3
quamo_floor(robot FOLDERS robot FLOORS body yaml LIBS PkgConfig::LIBXML2) # 3
quamo_floor(vision FOLDERS vision FLOORS body tflite image)          # 3
quamo_floor(eval FOLDERS eval FLOORS mocap filter robot)             # 4
quamo_floor(learn FOLDERS learn FLOORS eval LIBS PkgConfig::OPENBLAS PkgConfig::ZLIB) # 4b
quamo_floor(msg FOLDERS msg SOURCES ${QUAMO_GEN_SOURCES} FLOORS body # 3' (body: the pose type)
            LIBS PkgConfig::ZMQ PkgConfig::PROTOBUF_C)
quamo_floor(log FOLDERS log FLOORS common LIBS PkgConfig::LZ4 PkgConfig::ZSTD PkgConfig::ZLIB m) # 3'
quamo_floor(launch FOLDERS launch FLOORS msg yaml)                     # 4': the launcher
quamo_floor(pipeline FOLDERS pipeline FLOORS learn msg log robot image vision # 5 (liblo: VMC over OSC)
            LIBS PkgConfig::LIBLO)
quamo_floor(cli FOLDERS cli FLOORS msg)                              # 6: executables only
quamo_floor(bridge FOLDERS bridge SOURCES ${QUAMO_FOX_GEN_SOURCES} FLOORS msg body # 5': the live view
            LIBS PkgConfig::LWS PkgConfig::JANSSON)
target_include_directories(quamo_bridge PRIVATE ${QUAMO_FOX_GEN_DIR})
set_source_files_properties(${QUAMO_FOX_GEN_SOURCES} PROPERTIES COMPILE_OPTIONS "-w")
target_include_directories(quamo_msg PUBLIC ${QUAMO_GEN_DIR})
set_source_files_properties(${QUAMO_GEN_SOURCES} PROPERTIES COMPILE_OPTIONS "-w")
# The build tree has the installed layout's share/quamo/ (quamo_process_share_path), linked to
# the source tree: no source or build path is compiled into the libraries or tools.
file(MAKE_DIRECTORY ${CMAKE_BINARY_DIR}/share/quamo)
file(CREATE_LINK ${CMAKE_SOURCE_DIR}/data/robots ${CMAKE_BINARY_DIR}/share/quamo/robots SYMBOLIC)
file(CREATE_LINK ${CMAKE_SOURCE_DIR}/web ${CMAKE_BINARY_DIR}/share/quamo/web SYMBOLIC)
file(CREATE_LINK ${CMAKE_SOURCE_DIR}/../shared/data ${CMAKE_BINARY_DIR}/share/quamo/data SYMBOLIC)
# learned QuaMo: the default weights (models/quamo_default.qmw, docs/learn.md) are assembled
# into quamo_learn by src/learn/model.c with .incbin when the file exists.
set(QUAMO_DEFAULT_WEIGHTS ${CMAKE_SOURCE_DIR}/models/quamo_default.qmw)
if(EXISTS ${QUAMO_DEFAULT_WEIGHTS})
  set_property(SOURCE ${CMAKE_SOURCE_DIR}/src/learn/model.c APPEND PROPERTY COMPILE_DEFINITIONS
               QUAMO_HAVE_DEFAULT_WEIGHTS QUAMO_DEFAULT_WEIGHTS_PATH="${QUAMO_DEFAULT_WEIGHTS}")
  set_property(SOURCE ${CMAKE_SOURCE_DIR}/src/learn/model.c APPEND PROPERTY OBJECT_DEPENDS
               ${QUAMO_DEFAULT_WEIGHTS})
  set_property(SOURCE ${CMAKE_SOURCE_DIR}/tests/test_learn_nn.c APPEND PROPERTY
               COMPILE_DEFINITIONS QUAMO_TEST_HAVE_DEFAULT_WEIGHTS)
endif()
# the umbrella every executable and test links: all floors, cli on top
add_library(quamo INTERFACE)
target_link_libraries(quamo INTERFACE quamo_cli quamo_pipeline quamo_tflite quamo_bridge quamo_launch)

# --- executables: nodes/*.c and tools/*.c -> build/bin/quamo-<name> ---
file(GLOB QUAMO_EXE_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/nodes/*.c ${CMAKE_SOURCE_DIR}/tools/*.c)
foreach(src ${QUAMO_EXE_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  string(REPLACE "_" "-" exe ${name})
  add_executable(quamo-${exe} ${src})
  target_link_libraries(quamo-${exe} PRIVATE quamo)
  list(APPEND QUAMO_EXECUTABLES quamo-${exe})
endforeach()
# the worked example of a pose backend (examples/backend, docs/regressor.md): outside libquamo,
# public headers only; quamo-regressor offers it as --model pattern
add_library(quamo_example_backend STATIC ${CMAKE_SOURCE_DIR}/examples/backend/pattern_backend.c)
target_include_directories(quamo_example_backend PUBLIC ${CMAKE_SOURCE_DIR}/examples/backend)
target_link_libraries(quamo_example_backend PUBLIC quamo_vision)
target_link_libraries(quamo-regressor PRIVATE quamo_example_backend)

# --- tests: tests/test_*.c, one ctest each; exit 77 = skipped (e.g. shared data absent) ---
include(CTest)
# ASan+UBSan run the suite 2-5x slower (test_mcap's soak and crash tests most): a longer timeout
# there rather than lighter tests
if(QUAMO_SANITIZE)
  set(QUAMO_TEST_TIMEOUT 900)
else()
  set(QUAMO_TEST_TIMEOUT 300)
endif()
if(BUILD_TESTING)
  file(GLOB QUAMO_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/tests/test_*.c)
  foreach(src ${QUAMO_TEST_SOURCES})
    get_filename_component(name ${src} NAME_WE)
    add_executable(${name} ${src})
    target_link_libraries(${name} PRIVATE quamo)
    target_include_directories(${name} PRIVATE ${CMAKE_SOURCE_DIR}/tests ${CMAKE_SOURCE_DIR}/src)
    target_compile_definitions(${name} PRIVATE
      QUAMO_SOURCE_DIR="${CMAKE_SOURCE_DIR}" QUAMO_BINARY_DIR="${CMAKE_BINARY_DIR}")
    set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
    add_test(NAME ${name} COMMAND ${name})
    set_tests_properties(${name} PROPERTIES TIMEOUT ${QUAMO_TEST_TIMEOUT} SKIP_RETURN_CODE 77
      ENVIRONMENT "QUAMO_BIN=${CMAKE_BINARY_DIR}/bin")
    if(QUAMO_SANITIZE) # gcc says so with __SANITIZE_ADDRESS__, clang 14 does not
      target_compile_definitions(${name} PRIVATE QUAMO_SANITIZE=1)
    endif()
  endforeach()
  # Every public header as C++17 and as ISO C11, pedantic, linked (tests/headers_*.c*)
  file(GLOB QUAMO_PUBLIC_HEADERS CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/include/quamo/*.h)
  set(all "/* generated by CMakeLists.txt: every public header */\n#include <quamo/version.h>\n")
  foreach(h ${QUAMO_PUBLIC_HEADERS})
    get_filename_component(h ${h} NAME)
    string(APPEND all "#include <quamo/${h}>\n")
  endforeach()
  file(WRITE ${QUAMO_GEN_DIR}/all_headers.h.new "${all}")
  configure_file(${QUAMO_GEN_DIR}/all_headers.h.new ${QUAMO_GEN_DIR}/all_headers.h COPYONLY)
  foreach(t cxx c11)
    set(src ${CMAKE_SOURCE_DIR}/tests/headers_${t}.c)
    if(t STREQUAL cxx)
      set(src ${CMAKE_SOURCE_DIR}/tests/headers_cxx.cpp)
    endif()
    add_executable(test_headers_${t} ${src})
    target_link_libraries(test_headers_${t} PRIVATE quamo)
    target_include_directories(test_headers_${t} PRIVATE ${QUAMO_GEN_DIR})
    target_compile_options(test_headers_${t} PRIVATE -Wall -Wextra -Werror -pedantic)
    set_target_properties(test_headers_${t} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests
      CXX_STANDARD 17 CXX_STANDARD_REQUIRED ON CXX_EXTENSIONS OFF)
    add_test(NAME test_headers_${t} COMMAND test_headers_${t})
  endforeach()
  target_link_libraries(test_regressor_node PRIVATE quamo_example_backend)
  # Script tests: tests/test_*.sh run with bash, same conventions.
  file(GLOB QUAMO_SCRIPT_TESTS CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/tests/test_*.sh)
  foreach(src ${QUAMO_SCRIPT_TESTS})
    get_filename_component(name ${src} NAME_WE)
    add_test(NAME ${name} COMMAND bash ${src})
    set_tests_properties(${name} PROPERTIES TIMEOUT ${QUAMO_TEST_TIMEOUT} SKIP_RETURN_CODE 77
      ENVIRONMENT "QUAMO_BIN=${CMAKE_BINARY_DIR}/bin;QUAMO_SOURCE_DIR=${CMAKE_SOURCE_DIR};QUAMO_BINARY_DIR=${CMAKE_BINARY_DIR};QUAMO_SANITIZE=$<BOOL:${QUAMO_SANITIZE}>")
  endforeach()
  # installs, builds four programs against the prefix and packs a .deb: slow on a loaded machine
  set_tests_properties(test_install PROPERTIES TIMEOUT 900)
  # Fuzz regressions: tests/fuzz/regress/NAME/ holds inputs that once crashed fuzz target NAME;
  # fuzz_replay_NAME runs them through the target's entry point (no libFuzzer needed), so the
  # sanitizer build (QUAMO_SANITIZE, CI) fails again if the bug comes back.
  file(GLOB QUAMO_FUZZ_REGRESS LIST_DIRECTORIES true CONFIGURE_DEPENDS
       ${CMAKE_SOURCE_DIR}/tests/fuzz/regress/*)
  foreach(dir ${QUAMO_FUZZ_REGRESS})
    get_filename_component(name ${dir} NAME)
    if(IS_DIRECTORY ${dir} AND EXISTS ${CMAKE_SOURCE_DIR}/tests/fuzz/fuzz_${name}.c)
      add_executable(fuzz_replay_${name} ${CMAKE_SOURCE_DIR}/tests/fuzz/fuzz_${name}.c
                     ${CMAKE_SOURCE_DIR}/tests/fuzz/replay_main.c)
      target_include_directories(fuzz_replay_${name} PRIVATE ${CMAKE_SOURCE_DIR}/src)
      target_link_libraries(fuzz_replay_${name} PRIVATE quamo PkgConfig::ZLIB)
      set_target_properties(fuzz_replay_${name} PROPERTIES
                            RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
      add_test(NAME fuzz_replay_${name} COMMAND fuzz_replay_${name} ${dir})
      set_tests_properties(fuzz_replay_${name} PROPERTIES TIMEOUT ${QUAMO_TEST_TIMEOUT})
    endif()
  endforeach()
endif()

# --- fuzz targets: tests/fuzz/fuzz_*.c -> build/fuzz/fuzz_<name> (-DQUAMO_FUZZ=ON, clang) ---
if(QUAMO_FUZZ)
  file(GLOB QUAMO_FUZZ_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/tests/fuzz/fuzz_*.c)
  add_custom_target(fuzz)
  foreach(src ${QUAMO_FUZZ_SOURCES})
    get_filename_component(name ${src} NAME_WE)
    add_executable(${name} ${src})
    target_include_directories(${name} PRIVATE ${CMAKE_SOURCE_DIR}/src) # learn/checkpoint.h
    target_link_libraries(${name} PRIVATE quamo PkgConfig::ZLIB)
    target_link_options(${name} PRIVATE -fsanitize=fuzzer)
    set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/fuzz)
    add_dependencies(fuzz ${name})
  endforeach()
endif()

# --- libquamo for embedders (docs/embed.md): every floor but cli as one shared library
# (soname libquamo.so.MAJOR.MINOR while the major is 0) and one static archive; installed with
# the headers, the executables, the data the tools read at run time, quamo.pc and a CMake
# package (find_package(quamo) -> quamo::quamo); cpack -G DEB packages the same ---
if(NOT QUAMO_FUZZ)
  include(GNUInstallDirs)
  get_property(QUAMO_LIB_FLOORS GLOBAL PROPERTY QUAMO_FLOOR_TARGETS)
  get_property(QUAMO_LIB_DEPS GLOBAL PROPERTY QUAMO_FLOOR_LIBS)
  list(REMOVE_ITEM QUAMO_LIB_FLOORS quamo_cli)
  list(REMOVE_DUPLICATES QUAMO_LIB_DEPS)
  set(QUAMO_LIB_OBJECTS)
  foreach(f ${QUAMO_LIB_FLOORS})
    list(APPEND QUAMO_LIB_OBJECTS $<TARGET_OBJECTS:${f}>)
  endforeach()
  add_library(quamo_shared SHARED ${QUAMO_LIB_OBJECTS})
  add_library(quamo_static STATIC ${QUAMO_LIB_OBJECTS})
  foreach(t quamo_shared quamo_static)
    set_target_properties(${t} PROPERTIES OUTPUT_NAME quamo LINKER_LANGUAGE CXX
      LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib ARCHIVE_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
    target_include_directories(${t} PUBLIC $<BUILD_INTERFACE:${CMAKE_SOURCE_DIR}/include>
                               $<BUILD_INTERFACE:${QUAMO_GEN_DIR}> $<INSTALL_INTERFACE:include>)
    foreach(f ${QUAMO_LIB_FLOORS})
      add_dependencies(${t} ${f})
    endforeach()
  endforeach()
  set_target_properties(quamo_shared PROPERTIES EXPORT_NAME quamo VERSION ${PROJECT_VERSION}
    SOVERSION ${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR})
  target_link_libraries(quamo_shared PRIVATE ${QUAMO_LIB_DEPS} m)
  target_link_options(quamo_shared PRIVATE
                      -Wl,--version-script=${CMAKE_SOURCE_DIR}/packaging/libquamo.map)
  if(NOT QUAMO_SANITIZE) # clang links its ASan runtime into executables only
    target_link_options(quamo_shared PRIVATE -Wl,--no-undefined)
  endif()
  set_property(TARGET quamo_shared APPEND PROPERTY LINK_DEPENDS ${CMAKE_SOURCE_DIR}/packaging/libquamo.map)

  install(TARGETS quamo_shared EXPORT quamoTargets LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
  install(TARGETS quamo_static ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
  install(TARGETS ${QUAMO_EXECUTABLES} RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
  install(DIRECTORY ${CMAKE_SOURCE_DIR}/include/quamo DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}
          FILES_MATCHING PATTERN "*.h")
  install(FILES ${QUAMO_GEN_DIR}/quamo/version.h ${QUAMO_GEN_HEADERS}
          DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/quamo)
  # what the tools and users read at run time: share/quamo/ beside bin/ (quamo_share_path)
  install(FILES ${CMAKE_SOURCE_DIR}/proto/quamo.proto ${QUAMO_GEN_DIR}/quamo.fds
          DESTINATION ${CMAKE_INSTALL_DATADIR}/quamo/proto)
  install(DIRECTORY ${CMAKE_SOURCE_DIR}/data/robots DESTINATION ${CMAKE_INSTALL_DATADIR}/quamo)
  install(DIRECTORY ${CMAKE_SOURCE_DIR}/web DESTINATION ${CMAKE_INSTALL_DATADIR}/quamo
          PATTERN robot EXCLUDE)
  if(EXISTS ${QUAMO_DEFAULT_WEIGHTS})
    install(FILES ${QUAMO_DEFAULT_WEIGHTS} DESTINATION ${CMAKE_INSTALL_DATADIR}/quamo/models)
  endif()

  # quamo.pc: its prefix is found from where it lies (relocatable), LIBDIR/pkgconfig/..
  string(REGEX REPLACE "[^/]+" ".." QUAMO_PC_UP "${CMAKE_INSTALL_LIBDIR}/pkgconfig")
  set(QUAMO_PC_REQUIRES "libzmq libprotobuf-c liblz4 libzstd zlib openblas libxml-2.0 yaml-0.1 libjpeg libpng libavformat libavcodec libswscale libavutil libcamera liblo libwebsockets jansson")
  configure_file(${CMAKE_SOURCE_DIR}/packaging/quamo.pc.in ${CMAKE_BINARY_DIR}/quamo.pc @ONLY)
  install(FILES ${CMAKE_BINARY_DIR}/quamo.pc DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig)
  include(CMakePackageConfigHelpers)
  install(EXPORT quamoTargets NAMESPACE quamo:: FILE quamoTargets.cmake
          DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/quamo)
  configure_package_config_file(${CMAKE_SOURCE_DIR}/packaging/quamoConfig.cmake.in
    ${CMAKE_BINARY_DIR}/quamoConfig.cmake INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/quamo)
  write_basic_package_version_file(${CMAKE_BINARY_DIR}/quamoConfigVersion.cmake
    COMPATIBILITY SameMinorVersion)
  install(FILES ${CMAKE_BINARY_DIR}/quamoConfig.cmake ${CMAKE_BINARY_DIR}/quamoConfigVersion.cmake
          DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/quamo)

  # cpack -G DEB: one package, library + headers + tools; dependencies from the binaries
  # themselves (dpkg-shlibdeps: the Debian packages that hold every shared library they load)
  set(CPACK_GENERATOR DEB)
  set(CPACK_PACKAGE_NAME quamo)
  set(CPACK_PACKAGE_VENDOR "quamo")
  set(CPACK_PACKAGE_CONTACT "quamo developers <quamo@localhost>")
  set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "QuaMo online human-motion filter: library, headers and tools")
  set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
  set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
  set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
  set(CPACK_DEBIAN_PACKAGE_SECTION science)
  include(CPack)
endif()
