# The Python package wcs (docs/python.md): the extension module wcs._core (pybind11) and the pure
# Python layer, assembled in BUILD/python/wcs so that PYTHONPATH=BUILD/python imports the build;
# installed (component python) into WCS_PYTHON_INSTALL_DIR, which scripts/setup.sh points at the
# user site-packages of Debian's python3.
set(PYBIND11_FINDPYTHON ON)
find_package(pybind11 2.6 CONFIG REQUIRED)

# NO_EXTRAS: no link-time optimisation (the libraries are not LTO objects; it only slows the
# link) and no stripping.
pybind11_add_module(wcs_python MODULE NO_EXTRAS src/module.cc)
set_target_properties(wcs_python PROPERTIES CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
set_target_properties(wcs_python PROPERTIES OUTPUT_NAME _core LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/python/wcs)
target_link_libraries(wcs_python PRIVATE wcs::wcs wcs_options)

set(WCS_PYTHON_SOURCES __init__.py spaces.py)
foreach(f ${WCS_PYTHON_SOURCES})
  configure_file(wcs/${f} ${PROJECT_BINARY_DIR}/python/wcs/${f} COPYONLY)
endforeach()

set(WCS_PYTHON_INSTALL_DIR "${CMAKE_INSTALL_LIBDIR}/python${Python_VERSION_MAJOR}.${Python_VERSION_MINOR}/site-packages"
    CACHE STRING "Where `cmake --install --component python` puts the package wcs (relative: under the prefix)")
install(TARGETS wcs_python LIBRARY DESTINATION ${WCS_PYTHON_INSTALL_DIR}/wcs COMPONENT python)
list(TRANSFORM WCS_PYTHON_SOURCES PREPEND wcs/)
install(FILES ${WCS_PYTHON_SOURCES} DESTINATION ${WCS_PYTHON_INSTALL_DIR}/wcs COMPONENT python)

if(WCS_BUILD_TESTS)
  # The pytest suite against the build (not an installed copy), with the wcs executable for the
  # command-line equivalence tests.
  add_test(NAME python_tests
           COMMAND ${Python_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/tests)
  set_tests_properties(python_tests PROPERTIES
                       ENVIRONMENT "PYTHONPATH=${PROJECT_BINARY_DIR}/python;WCS_BINARY=$<TARGET_FILE:wcs>;WCS_SOURCE_DIR=${PROJECT_SOURCE_DIR};OMP_NUM_THREADS=2"
                       TIMEOUT 600)
endif()
