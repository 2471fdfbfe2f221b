//! Running a study on a cluster: the study is split into shards
//! (`run --shard K/N`, one directory each), the shards run as a batch
//! system's job array, and a dependent job merges them. [`shards`] tells
//! which shard directories are complete (so that a re-submission runs only
//! the others); [`slurm`] renders the Slurm batch scripts and `sbatch`
//! arguments; [`command`] is `regenopt slurm`, which writes and submits them.

pub mod command;
pub mod shards;
pub mod slurm;
