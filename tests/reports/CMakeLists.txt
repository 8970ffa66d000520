ssme_add_unit_tests(reports DEPS ssme_reports UNITS html_report_test leaderboard_test run_comparison_test
                    statistics_json_test tables_test terminal_table_test)
