//! PPO settings of the perceptive motion policy: CAJun's CPU preset (1024 environments × 24
//! steps, [256, 128, 64] ELU; docs/cajun.md for the sizing) with the iteration count the 2-hour
//! budget of the issue allows at the measured speed (docs/perceptive_jumping.md).

use crate::run::TrainSettings;

/// The default of `hilo train perceptive-jumping`.
pub fn train_settings() -> TrainSettings {
    TrainSettings { iterations: 3000, save_interval: 25, ..crate::cajun::train::train_settings() }
}
