//! The Monte-Carlo campaign of §V-F, made a benchmark of constrained laws: every law on every
//! ordered pair of N poses, through the one servo loop.
//!
//! | paper / command | here |
//! |---|---|
//! | "9900 servoings … 100 initial and final poses" (§V-F) | [`pairs::Pairs`], [`poses::random_poses`] |
//! | the laws compared, and their plants | [`laws`] |
//! | poses on the gantry, `poses.csv` | [`pose_set`] |
//! | one servoing | [`servoing::servo`] |
//! | the runs, in parallel, written as they end | [`run::Campaign::run`] |
//! | "98 % converge … with the maximum weight being less than 20" | [`summary`] |
//! | `summary.json`, `campaign.md`, the histograms | [`output`] |
//! | `--shard K/N`, `campaign merge` | [`pairs::Shard`], [`merge`] |
//! | `cservo bench`'s tracker and stall figures | [`speed`] |

pub mod laws;
pub mod merge;
pub mod output;
pub mod pairs;
pub mod pose_set;
pub mod poses;
pub mod run;
pub mod servoing;
pub mod speed;
pub mod summary;
