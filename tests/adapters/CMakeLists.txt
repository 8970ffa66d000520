ssme_add_unit_tests(adapters DEPS ssme_adapters ssme_metrics
                    UNITS camera_conventions_test conventions_test equivalence_test ground_truth_test
                          prediction_test recipes_test temporal_filter_test)
# The plan of `ssme_eval prepare` runs on the synthetic Multiface-shaped tree.
ssme_add_unit_tests(adapters DEPS ssme_adapters ssme_synthetic UNITS multiface_prepare_test)
