# report: the calibration report (report.md, figure data, gnuplot scripts and PNGs; docs/report.md).
ldvcal_add_module(report SOURCES calibration_report.cpp gnuplot.cpp parameter_statistics.cpp
  PUBLIC_DEPS ldvcal::estimation ldvcal::ins ldvcal::io)
