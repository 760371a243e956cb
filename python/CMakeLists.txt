# The Python module: tofsim._tofsim (pybind11) plus the pure-Python package, assembled in
# build/python/tofsim so that PYTHONPATH=build/python imports it. Debian's /usr/bin/python3
# (-DPython_EXECUTABLE) has numpy.

# Python stages (python_stage.h), for the module and for the tofsim command's embedded
# interpreter: Python's headers only, no libpython (the module must not link it).
add_library(tof_python_stage STATIC python_stage.cpp)
target_link_libraries(tof_python_stage PUBLIC tof pybind11::headers Python::Module)
target_include_directories(tof_python_stage PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})

pybind11_add_module(_tofsim module.cpp)
# Every symbol of tof in the module, so that C++ stage plugins loaded from Python resolve them.
target_link_libraries(_tofsim PRIVATE tof tof_python_stage)
target_link_options(_tofsim PRIVATE -Wl,--whole-archive $<TARGET_FILE:tof> -Wl,--no-whole-archive)
set_target_properties(_tofsim PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/python/tofsim)

set(TOF_PYTHON_SOURCES __init__.py distributed.py)
foreach(f ${TOF_PYTHON_SOURCES})
  add_custom_command(OUTPUT ${PROJECT_BINARY_DIR}/python/tofsim/${f}
                     COMMAND ${CMAKE_COMMAND} -E copy ${CMAKE_CURRENT_SOURCE_DIR}/tofsim/${f}
                             ${PROJECT_BINARY_DIR}/python/tofsim/${f}
                     DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/tofsim/${f})
  list(APPEND TOF_PYTHON_COPIES ${PROJECT_BINARY_DIR}/python/tofsim/${f})
endforeach()
add_custom_target(tofsim_python ALL DEPENDS ${TOF_PYTHON_COPIES})
add_dependencies(_tofsim tofsim_python)

if(TOF_BUILD_TESTS)
  add_test(NAME python_module
    COMMAND ${Python_EXECUTABLE} -m unittest discover -s ${CMAKE_CURRENT_SOURCE_DIR}/tests -v)
  set_tests_properties(python_module PROPERTIES ENVIRONMENT
    "PYTHONPATH=${PROJECT_BINARY_DIR}/python;TOFSIM=$<TARGET_FILE:tofsim>;TOF_SOURCE_DIR=${PROJECT_SOURCE_DIR};TOF_EXAMPLE_PLUGIN=$<TARGET_FILE:tofsim_example_stage>")
endif()
