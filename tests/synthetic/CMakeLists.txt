# The generator's own tests need only the synthetic library (and io); the behaviour suite runs
# every simulated tracker through the adapters, metrics and runner.
ssme_add_unit_tests(synthetic DEPS ssme_synthetic UNITS face_model_test generator_test
                    LABELS synthetic)
ssme_add_unit_tests(synthetic DEPS ssme_synthetic ssme_benchmark UNITS behaviour_test)
# The Multiface-shaped tree, read back with the GT loader's head-pose reader.
ssme_add_unit_tests(synthetic DEPS ssme_synthetic ssme_adapters UNITS multiface_tree_test
                    LABELS synthetic)
set_tests_properties(synthetic_behaviour_test PROPERTIES COST 19)
set_tests_properties(synthetic_generator_test PROPERTIES COST 60)
