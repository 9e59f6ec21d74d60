#pragma once
// The config keys of EstimatorConfig, one row each (common/option_table.h): VINS-Fusion's own
// names where VINS has the setting (keyframe_parallax, max_solver_time, estimate_td, ...), ours
// as they were (window_size, solver_threads, acc_max, ...), and every other tunable under the
// `estimator.` namespace: `estimator.<field>`, `estimator.init.<field>` (EstimatorInitConfig),
// `estimator.failure.<field>` (EstimatorFailureConfig). docs/configuration.md lists them all
// (`supervins run --print-config` prints them with their values).
//
// Not rows here, because the config reader decides them with more than the file (the run
// command's --mono / --stereo, a dataset's calibration): imu, num_of_cam, body_T_cam0/1.

#include "supervins/common/option_table.h"
#include "supervins/estimator/estimator_config.h"

namespace supervins {

const OptionTable<EstimatorConfig>& estimatorOptionTable();

}  // namespace supervins
