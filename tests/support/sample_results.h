// Made-up evaluation results with every report filled in, for tests of
// the reports (reports_test) and of what reads their CSV files
// (write_sample_reports, tests/python/test_plot_reports.py).
#ifndef ACTIONCACHE_TESTS_SUPPORT_SAMPLE_RESULTS_H_
#define ACTIONCACHE_TESTS_SUPPORT_SAMPLE_RESULTS_H_

#include "actioncache/experiment/protocol.h"

namespace actioncache::testing {

// Two noise seeds of 12 episodes (4 per task) per condition, both key
// sources, three cache sizes and the live one, five replacement policies.
experiment::ExperimentResults SampleResults();

}  // namespace actioncache::testing

#endif  // ACTIONCACHE_TESTS_SUPPORT_SAMPLE_RESULTS_H_
