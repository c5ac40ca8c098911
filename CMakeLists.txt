# frictionfmu: every FMU under fmus/ as FMI 2.0 and FMI 3.0 co-simulation archives from one C source.
#   build/fmus/fmi2/<Name>.fmu   build/fmus/fmi3/<Name>.fmu
# Each FMU's variables are declared once, in fmus/<Name>/model.toml; tools/fmugen/fmugen.py generates both
# modelDescription.xml files, buildDescription.xml and the C variable table from it at configure time.
# `pip install .` / `pip wheel .` (scikit-build-core, pyproject.toml) runs this same build and installs the FMUs
# and the scenarios into the package: frictionfmu/fmus/fmi2|fmi3/<Name>.fmu, frictionfmu/scenarios/.
cmake_minimum_required(VERSION 3.20)
project(frictionfmu LANGUAGES NONE)
# An editable install (`make venv`) carries no FMUs (frictionfmu.resources finds `make fmus`'s in build/), so
# its build stops here: it stays fast and nothing is rebuilt at import.
if(SKBUILD_STATE STREQUAL "editable")
  return()
endif()
enable_language(C)

set(CMAKE_C_STANDARD 11)
set(CMAKE_C_STANDARD_REQUIRED ON)
set(CMAKE_C_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

option(FRICTIONFMU_SANITIZE "Build the FMUs with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(FRICTIONFMU_DOC_PLOTS "Simulate each FMU to put a result plot into its documentation" ON)

find_package(Python3 REQUIRED COMPONENTS Interpreter)

# The FMI headers come from the installed fmpy package, never from a copy in this repository.
execute_process(
  COMMAND ${Python3_EXECUTABLE} -c "import fmpy, os; print(os.path.join(os.path.dirname(fmpy.__file__), 'c-code'))"
  OUTPUT_VARIABLE FMI_HEADERS_DIR OUTPUT_STRIP_TRAILING_WHITESPACE RESULT_VARIABLE _rc)
if(NOT _rc EQUAL 0 OR NOT EXISTS "${FMI_HEADERS_DIR}/fmi3Functions.h")
  message(FATAL_ERROR "fmpy's FMI headers not found with ${Python3_EXECUTABLE}; run 'make venv' first")
endif()

set(FMU_WARNINGS -Wall -Wextra -Wpedantic -Werror)
# One floating-point result on every platform: no FMA contraction (aarch64 gcc contracts by default in GNU mode).
set(FMU_FP_FLAGS -ffp-contract=off)
include(${CMAKE_SOURCE_DIR}/cmake/fmi_platforms.cmake)
fmi_platforms(${CMAKE_SYSTEM_NAME} ${CMAKE_SYSTEM_PROCESSOR} FMI2_PLATFORM FMI3_PLATFORM FMU_LIB_EXT)

# Cross builds (issue 14). The native build is the one that packages; for every cmake/toolchain-<triple>.cmake
# whose compiler is installed it builds this same project again with that toolchain and
# FRICTIONFMU_STAGE_ROOT set, which builds only the FMU libraries, straight into the native build's stage
# folders (binaries/<platform>/), so every archive carries every platform built.
set(FRICTIONFMU_STAGE_ROOT "" CACHE PATH "Set by the native build for its cross builds: stage root to put the FMU libraries into")
option(FRICTIONFMU_CROSS "Also build the FMU libraries for every platform of cmake/toolchain-*.cmake whose compiler is installed" ON)
set(CROSS_TAGS "")
if(NOT FRICTIONFMU_STAGE_ROOT AND FRICTIONFMU_CROSS AND NOT FRICTIONFMU_SANITIZE)
  file(GLOB toolchains ${CMAKE_SOURCE_DIR}/cmake/toolchain-*.cmake)
  foreach(tc ${toolchains})
    get_filename_component(tag ${tc} NAME_WE)
    string(REPLACE "toolchain-" "" tag ${tag})
    toolchain_facts(${tc} cc sys proc)
    fmi_platforms(${sys} ${proc} p2 p3 ext)
    unset(CROSS_CC_${tag} CACHE)  # look again at every configure: a compiler may come or go
    find_program(CROSS_CC_${tag} ${cc})
    if(CROSS_CC_${tag})
      list(APPEND CROSS_TAGS ${tag})
      set(CROSS_TOOLCHAIN_${tag} ${tc})
      set(CROSS_PLATFORM2_${tag} ${p2})
      set(CROSS_PLATFORM3_${tag} ${p3})
      set(CROSS_EXT_${tag} ${ext})
    else()
      message(WARNING "${cc} not found: the FMU archives get no ${p2} (FMI 2) / ${p3} (FMI 3) binaries "
                      "(the cross compilers .ci/run installs build every platform)")
    endif()
  endforeach()
endif()
set(FMI2_PLATFORMS ${FMI2_PLATFORM})
set(FMI3_PLATFORMS ${FMI3_PLATFORM})
foreach(tag ${CROSS_TAGS})
  list(APPEND FMI2_PLATFORMS ${CROSS_PLATFORM2_${tag}})
  list(APPEND FMI3_PLATFORMS ${CROSS_PLATFORM3_${tag}})
endforeach()

# add_fmu(model_dir out_dir with_cross): the FMI 2 and FMI 3 libraries of one model; in the native build also
# its archives, with the cross builds' libraries when with_cross is ON.
function(add_fmu model_dir out_dir with_cross)
  get_filename_component(name ${model_dir} NAME)
  set(spec ${model_dir}/model.toml)
  set(gen ${CMAKE_BINARY_DIR}/gen/${name})
  set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${spec} ${CMAKE_SOURCE_DIR}/tools/fmugen/fmugen.py
               ${CMAKE_SOURCE_DIR}/tools/fmugen/docspec.py)
  if(EXISTS ${model_dir}/doc.html)
    set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${model_dir}/doc.html)
  endif()
  set(plat2 ${FMI2_PLATFORM})
  set(plat3 ${FMI3_PLATFORM})
  set(cross_tags "")
  if(with_cross)
    set(plat2 ${FMI2_PLATFORMS})
    set(plat3 ${FMI3_PLATFORMS})
    set(cross_tags ${CROSS_TAGS})
  endif()
  string(REPLACE ";" "," plat2_arg "${plat2}")
  string(REPLACE ";" "," plat3_arg "${plat3}")
  execute_process(COMMAND ${Python3_EXECUTABLE} ${CMAKE_SOURCE_DIR}/tools/fmugen/fmugen.py ${spec} --out ${gen}
                          --platforms2 ${plat2_arg} --platforms3 ${plat3_arg}
                  RESULT_VARIABLE rc)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "fmugen failed for ${spec}")
  endif()
  foreach(ver 2 3)
    file(READ ${gen}/sources${ver}.txt rel_sources)
    set(sources "")
    set(header_dirs ${CMAKE_SOURCE_DIR}/src_c/fmi ${model_dir} ${gen})
    foreach(s ${rel_sources})
      list(APPEND sources ${CMAKE_SOURCE_DIR}/${s})
      get_filename_component(d ${CMAKE_SOURCE_DIR}/${s} DIRECTORY)
      list(APPEND header_dirs ${d})
    endforeach()
    list(REMOVE_DUPLICATES header_dirs)
    set(headers "")
    foreach(d ${header_dirs})
      file(GLOB hs ${d}/*.h)
      list(APPEND headers ${hs})
    endforeach()
    set(target ${name}_fmi${ver})
    if(FRICTIONFMU_STAGE_ROOT)
      set(stage ${FRICTIONFMU_STAGE_ROOT}/fmi${ver}/${name})
    else()
      set(stage ${CMAKE_BINARY_DIR}/stage/fmi${ver}/${name})
    endif()
    set(plat ${FMI${ver}_PLATFORM})
    add_library(${target} SHARED ${sources})
    target_include_directories(${target} PRIVATE ${header_dirs} ${FMI_HEADERS_DIR})
    target_compile_options(${target} PRIVATE ${FMU_WARNINGS} ${FMU_FP_FLAGS})
    # One library, optimised as a whole (issue 18): the FMI layer's calls of the model glue (model_do_step,
    # model_eval_outputs) and the glue's calls of its core inline across files. The link step compiles, so it
    # gets the same warnings and floating-point flags (results bit for bit those of the separate compilation).
    if(NOT FRICTIONFMU_SANITIZE)
      target_compile_options(${target} PRIVATE -flto)
      target_link_options(${target} PRIVATE -flto ${FMU_WARNINGS} ${FMU_FP_FLAGS})
    endif()
    # unprefixed fmi2.../fmi3... exports, as the FMI 3 buildDescription.xml asks
    target_compile_definitions(${target} PRIVATE FMI3_OVERRIDE_FUNCTION_PREFIX=1)
    target_link_libraries(${target} PRIVATE m)
    if(WIN32)
      # C99 printf (%zu, %g as on Linux) from mingw's own stdio, not msvcrt's; the GCC runtime linked in
      # statically, so the DLL imports only system DLLs (KERNEL32, msvcrt).
      target_compile_definitions(${target} PRIVATE __USE_MINGW_ANSI_STDIO=1)
      target_link_options(${target} PRIVATE -static-libgcc -static)
    endif()
    if(FRICTIONFMU_SANITIZE)
      target_compile_options(${target} PRIVATE -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
      target_link_options(${target} PRIVATE -fsanitize=address,undefined)
    endif()
    set_target_properties(${target} PROPERTIES OUTPUT_NAME ${name} PREFIX "" C_VISIBILITY_PRESET hidden
                          LIBRARY_OUTPUT_DIRECTORY ${stage}/binaries/${plat}
                          RUNTIME_OUTPUT_DIRECTORY ${stage}/binaries/${plat}
                          ARCHIVE_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/implib/fmi${ver})
    if(FRICTIONFMU_STAGE_ROOT)
      continue()
    endif()
    set(cross_libs "")
    foreach(tag ${cross_tags})
      list(APPEND cross_libs ${stage}/binaries/${CROSS_PLATFORM${ver}_${tag}}/${name}${CROSS_EXT_${tag}})
    endforeach()
    set(fmu ${out_dir}/fmi${ver}/${name}.fmu)
    string(REPLACE ";" "|" sources_arg "${sources}")
    string(REPLACE ";" "|" headers_arg "${headers}")
    string(REPLACE ";" "|" platforms_arg "${plat${ver}}")
    add_custom_command(
      OUTPUT ${fmu}
      COMMAND ${CMAKE_COMMAND} -DSTAGE=${stage} -DFMU=${fmu} -DVER=${ver} -DGEN=${gen}
              -DSOURCES=${sources_arg} -DHEADERS=${headers_arg} -DPLATFORMS=${platforms_arg}
              -DPYTHON=${Python3_EXECUTABLE}
              -DDOCPLOT=${CMAKE_SOURCE_DIR}/tools/fmugen/docplot.py -DDOC_PLOTS=${FRICTIONFMU_DOC_PLOTS}
              -DSPEC=${spec} -P ${CMAKE_SOURCE_DIR}/cmake/package_fmu.cmake
      DEPENDS ${target} ${cross_libs} ${gen}/fmi${ver}/modelDescription.xml ${CMAKE_SOURCE_DIR}/cmake/package_fmu.cmake
              ${CMAKE_SOURCE_DIR}/tools/fmugen/docplot.py ${CMAKE_SOURCE_DIR}/tools/fmugen/docspec.py
              ${gen}/documentation/index.html ${headers}
      COMMENT "Packaging ${fmu}" VERBATIM)
    add_custom_target(${target}_fmu ALL DEPENDS ${fmu})
    foreach(tag ${cross_tags})
      add_dependencies(${target}_fmu cross_${tag})
    endforeach()
  endforeach()
endfunction()

file(GLOB model_specs ${CMAKE_SOURCE_DIR}/fmus/*/model.toml)

# One cross build per installed toolchain, of the FMUs under fmus/ (the benchmark FMUs stay native).
include(ExternalProject)
foreach(tag ${CROSS_TAGS})
  set(libs "")
  foreach(spec ${model_specs})
    get_filename_component(d ${spec} DIRECTORY)
    get_filename_component(n ${d} NAME)
    foreach(ver 2 3)
      list(APPEND libs ${CMAKE_BINARY_DIR}/stage/fmi${ver}/${n}/binaries/${CROSS_PLATFORM${ver}_${tag}}/${n}${CROSS_EXT_${tag}})
    endforeach()
  endforeach()
  ExternalProject_Add(cross_${tag}
    SOURCE_DIR ${CMAKE_SOURCE_DIR}
    BINARY_DIR ${CMAKE_BINARY_DIR}/cross/${tag}
    DOWNLOAD_COMMAND "" UPDATE_COMMAND "" INSTALL_COMMAND ""
    CMAKE_ARGS -DCMAKE_TOOLCHAIN_FILE=${CROSS_TOOLCHAIN_${tag}} -DCMAKE_BUILD_TYPE=${CMAKE_BUILD_TYPE}
               -DPython3_EXECUTABLE=${Python3_EXECUTABLE} -DFRICTIONFMU_STAGE_ROOT=${CMAKE_BINARY_DIR}/stage
    BUILD_ALWAYS ON
    BUILD_BYPRODUCTS ${libs})
endforeach()

foreach(spec ${model_specs})
  get_filename_component(d ${spec} DIRECTORY)
  add_fmu(${d} ${CMAKE_BINARY_DIR}/fmus ON)
  if(SKBUILD)
    get_filename_component(name ${d} NAME)
    foreach(ver 2 3)
      install(FILES ${CMAKE_BINARY_DIR}/fmus/fmi${ver}/${name}.fmu DESTINATION frictionfmu/fmus/fmi${ver})
    endforeach()
  endif()
endforeach()
if(SKBUILD)
  install(DIRECTORY ${CMAKE_SOURCE_DIR}/scenarios/ DESTINATION frictionfmu/scenarios)
  return()  # the wheel carries no benchmark FMUs
endif()

if(FRICTIONFMU_STAGE_ROOT)
  return()
endif()

# FMUs built only for the benchmarks (e.g. the trivial integrator floor).
file(GLOB bench_specs ${CMAKE_SOURCE_DIR}/benchmarks/fmus/*/model.toml)
foreach(spec ${bench_specs})
  get_filename_component(d ${spec} DIRECTORY)
  add_fmu(${d} ${CMAKE_BINARY_DIR}/bench-fmus OFF)
endforeach()
