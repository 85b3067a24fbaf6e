# report tests: parameter statistics, gnuplot runs and the whole report on a short simulated drive.
ldvcal_add_test(report parameter_statistics_test.cpp gnuplot_test.cpp calibration_report_test.cpp)
target_link_libraries(ldvcal_test_report PRIVATE ldvcal::sim)
