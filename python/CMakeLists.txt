# The Python package ssme (docs/python.md): the extension module ssme._ssme, a program layer over
# the libraries like exe/, and the pure-Python layer python/ssme/. The build tree holds the whole
# package in <build>/python/ssme (importable with PYTHONPATH=<build>/python); cmake --install puts
# it in SSME_PYTHON_INSTALL_DIR, pip through setup.py.
set(PYBIND11_FINDPYTHON ON)
set(Python_EXECUTABLE ${SSME_PYTHON_EXECUTABLE})
find_package(pybind11 2.10 CONFIG REQUIRED)

set(SSME_PYTHON_BUILD_DIR ${CMAKE_BINARY_DIR}/python)
# NO_EXTRAS: no link-time optimisation or stripping (they only lengthen the link); symbols stay
# hidden as pybind11 recommends.
pybind11_add_module(_ssme MODULE NO_EXTRAS
  src/array_frames.cc src/cameras_module.cc src/data_module.cc src/metrics_module.cc src/module.cc
  src/numpy_views.cc)
target_include_directories(_ssme PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(_ssme PRIVATE ssme_reports ssme_benchmark ssme_warnings)
set_target_properties(_ssme PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${SSME_PYTHON_BUILD_DIR}/ssme
                      CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)

# The pure-Python modules and the shipped topology descriptors beside the extension module.
set(SSME_PYTHON_SOURCES __init__.py _arrays.py _data.py plot.py)
foreach(source ${SSME_PYTHON_SOURCES})
  configure_file(ssme/${source} ${SSME_PYTHON_BUILD_DIR}/ssme/${source} COPYONLY)
endforeach()
foreach(descriptor ${SSME_SHIPPED_DESCRIPTORS})
  configure_file(${PROJECT_SOURCE_DIR}/regions/${descriptor}
                 ${SSME_PYTHON_BUILD_DIR}/ssme/regions/${descriptor} COPYONLY)
endforeach()

# Debian installs its own modules in lib/python3/dist-packages and searches
# <prefix>/lib/python3.X/dist-packages for /usr and /usr/local.
set(SSME_PYTHON_INSTALL_DIR
    "lib/python${Python_VERSION_MAJOR}.${Python_VERSION_MINOR}/dist-packages"
    CACHE STRING "Where cmake --install puts the ssme package, relative to the prefix")
install(TARGETS _ssme LIBRARY DESTINATION ${SSME_PYTHON_INSTALL_DIR}/ssme)
list(TRANSFORM SSME_PYTHON_SOURCES PREPEND ssme/ OUTPUT_VARIABLE ssme_python_files)
install(FILES ${ssme_python_files} DESTINATION ${SSME_PYTHON_INSTALL_DIR}/ssme)
list(TRANSFORM SSME_SHIPPED_DESCRIPTORS PREPEND ${PROJECT_SOURCE_DIR}/regions/
     OUTPUT_VARIABLE ssme_python_descriptors)
install(FILES ${ssme_python_descriptors} DESTINATION ${SSME_PYTHON_INSTALL_DIR}/ssme/regions)

if(SSME_BUILD_TESTS)
  # The pytest suite from the build tree: ssme_synth makes the data, ssme_eval is the reference the
  # Python results must equal bit for bit.
  add_test(NAME python_pytest
           COMMAND ${Python_EXECUTABLE} -m pytest -q -p no:cacheprovider
                   --basetemp=${CMAKE_CURRENT_BINARY_DIR}/pytest_tmp
                   ${CMAKE_CURRENT_SOURCE_DIR}/tests)
  set_tests_properties(python_pytest PROPERTIES
    ENVIRONMENT "PYTHONPATH=${SSME_PYTHON_BUILD_DIR};PYTHONDONTWRITEBYTECODE=1;SSME_EVAL=$<TARGET_FILE:ssme_eval>;SSME_SYNTH=$<TARGET_FILE:ssme_synth>;MPLBACKEND=Agg"
    TIMEOUT 600 COST 40)
  # The documented install routes: pip into a venv (setup.py, reusing this build tree), and
  # cmake --install; each then imports ssme outside the source and build trees.
  add_test(NAME python_install
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tests/install_routes.sh ${Python_EXECUTABLE}
                   ${PROJECT_SOURCE_DIR} ${CMAKE_BINARY_DIR}
                   ${CMAKE_CURRENT_BINARY_DIR}/install_routes)
  set_tests_properties(python_install PROPERTIES TIMEOUT 600 COST 30)
endif()
