# frictionfmu: every FMU under fmus/ as FMI 2.0 and FMI 3.0 co-simulation archives from one C source.
#   build/fmus/fmi2/<Name>.fmu   build/fmus/fmi3/<Name>.fmu
# Each FMU's variables are declared once, in fmus/<Name>/model.toml; tools/fmugen/fmugen.py generates both
# modelDescription.xml files, buildDescription.xml and the C variable table from it at configure time.
cmake_minimum_required(VERSION 3.20)
project(frictionfmu C)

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
set(FMI2_PLATFORM linux64)
set(FMI3_PLATFORM x86_64-linux)

function(add_fmu model_dir out_dir)
  get_filename_component(name ${model_dir} NAME)
  set(spec ${model_dir}/model.toml)
  set(gen ${CMAKE_BINARY_DIR}/gen/${name})
  set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${spec} ${CMAKE_SOURCE_DIR}/tools/fmugen/fmugen.py)
  if(EXISTS ${model_dir}/doc.html)
    set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${model_dir}/doc.html)
  endif()
  execute_process(COMMAND ${Python3_EXECUTABLE} ${CMAKE_SOURCE_DIR}/tools/fmugen/fmugen.py ${spec} --out ${gen}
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
    set(stage ${CMAKE_BINARY_DIR}/stage/fmi${ver}/${name})
    set(plat ${FMI${ver}_PLATFORM})
    add_library(${target} SHARED ${sources})
    target_include_directories(${target} PRIVATE ${header_dirs} ${FMI_HEADERS_DIR})
    target_compile_options(${target} PRIVATE ${FMU_WARNINGS})
    target_link_libraries(${target} PRIVATE m)
    if(FRICTIONFMU_SANITIZE)
      target_compile_options(${target} PRIVATE -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
      target_link_options(${target} PRIVATE -fsanitize=address,undefined)
    endif()
    set_target_properties(${target} PROPERTIES OUTPUT_NAME ${name} PREFIX "" C_VISIBILITY_PRESET hidden
                          LIBRARY_OUTPUT_DIRECTORY ${stage}/binaries/${plat})
    set(fmu ${out_dir}/fmi${ver}/${name}.fmu)
    string(REPLACE ";" "|" sources_arg "${sources}")
    string(REPLACE ";" "|" headers_arg "${headers}")
    add_custom_command(
      OUTPUT ${fmu}
      COMMAND ${CMAKE_COMMAND} -DSTAGE=${stage} -DFMU=${fmu} -DVER=${ver} -DGEN=${gen}
              -DSOURCES=${sources_arg} -DHEADERS=${headers_arg} -DPYTHON=${Python3_EXECUTABLE}
              -DDOCPLOT=${CMAKE_SOURCE_DIR}/tools/fmugen/docplot.py -DDOC_PLOTS=${FRICTIONFMU_DOC_PLOTS}
              -P ${CMAKE_SOURCE_DIR}/cmake/package_fmu.cmake
      DEPENDS ${target} ${gen}/fmi${ver}/modelDescription.xml ${CMAKE_SOURCE_DIR}/cmake/package_fmu.cmake
              ${CMAKE_SOURCE_DIR}/tools/fmugen/docplot.py ${headers}
      COMMENT "Packaging ${fmu}" VERBATIM)
    add_custom_target(${target}_fmu ALL DEPENDS ${fmu})
  endforeach()
endfunction()

file(GLOB model_specs ${CMAKE_SOURCE_DIR}/fmus/*/model.toml)
foreach(spec ${model_specs})
  get_filename_component(d ${spec} DIRECTORY)
  add_fmu(${d} ${CMAKE_BINARY_DIR}/fmus)
endforeach()

# FMUs built only for the benchmarks (e.g. the trivial integrator floor).
file(GLOB bench_specs ${CMAKE_SOURCE_DIR}/benchmarks/fmus/*/model.toml)
foreach(spec ${bench_specs})
  get_filename_component(d ${spec} DIRECTORY)
  add_fmu(${d} ${CMAKE_BINARY_DIR}/bench-fmus)
endforeach()
