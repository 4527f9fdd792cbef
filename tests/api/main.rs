//! Integration tests of `spp serve`: each test starts the real binary on
//! port 0 with a fresh data directory (see [`helpers::spawn_app`]) and
//! talks HTTP to it. Jobs use the coarse mesh (`mesh_size` 1 mm) and a
//! short driver travel so a solve takes seconds.

mod browser;
mod contract;
mod crash;
mod discrepancy;
mod guard;
mod hardening;
mod helpers;
mod jobs;
mod metrics;
mod queue;
mod readers;
mod remote;
mod submit;
mod terminal;
