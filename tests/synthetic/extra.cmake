# The generator's own tests need only the synthetic library (and io); the behaviour tests
# (behaviour_test.cc) use the adapters, metrics and runner through the default
# SSME_TEST_DEPS_synthetic.
foreach(unit face_model_test generator_test)
  if(EXISTS ${CMAKE_CURRENT_LIST_DIR}/${unit}.cc)
    ssme_add_test(synthetic_${unit} SOURCES ${CMAKE_CURRENT_LIST_DIR}/${unit}.cc DEPS ssme_synthetic
                  LABELS synthetic)
  endif()
endforeach()
