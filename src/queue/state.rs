//! Job states and the one pure function that says which state an event
//! leads to. The SQL statements of [`super::sqlite`] only ever move a job
//! along an edge this function allows (each guards on the `from` state).
//!
//! ```text
//! queued --claim--> running --complete--> succeeded
//!    ^                 |  \---fail------> failed
//!    +----release------+   \--orphaned--> queued (attempts < 3) | failed (attempts >= 3)
//! queued | running --cancel--> cancelled
//! ```

use serde::Serialize;

/// Claims after which an orphaned job fails instead of being queued again.
pub const MAX_ATTEMPTS: i64 = 3;

/// A job's state: `queued` -> `running` -> `succeeded` | `failed` |
/// `cancelled` (a running job whose lease lapses is `queued` again).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, utoipa::ToSchema)]
#[serde(rename_all = "lowercase")]
#[schema(as = State)]
pub enum JobState {
    Queued,
    Running,
    Succeeded,
    Failed,
    Cancelled,
}

impl JobState {
    pub const ALL: [JobState; 5] = [
        JobState::Queued,
        JobState::Running,
        JobState::Succeeded,
        JobState::Failed,
        JobState::Cancelled,
    ];

    pub fn as_str(self) -> &'static str {
        match self {
            JobState::Queued => "queued",
            JobState::Running => "running",
            JobState::Succeeded => "succeeded",
            JobState::Failed => "failed",
            JobState::Cancelled => "cancelled",
        }
    }

    pub fn parse(s: &str) -> Option<JobState> {
        JobState::ALL.into_iter().find(|st| st.as_str() == s)
    }

    /// No event leaves this state.
    pub fn is_terminal(self) -> bool {
        matches!(
            self,
            JobState::Succeeded | JobState::Failed | JobState::Cancelled
        )
    }
}

/// What happened to a job.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Event {
    /// A worker took it.
    Claim,
    /// Its worker finished it (or its content hash matched a finished job).
    Complete,
    /// Its worker gave up on it (solver error, panic).
    Fail,
    /// Its worker gave it back unfinished (shutdown).
    Release,
    /// Its worker stopped sending heartbeats; `attempts` claims so far.
    Orphaned { attempts: i64 },
    /// A user cancelled its sweep.
    Cancel,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
#[error("a {from:?} job cannot take the event {event:?}")]
pub struct InvalidTransition {
    pub from: JobState,
    pub event: Event,
}

/// The state `event` takes a job in state `from` to.
pub fn transition(from: JobState, event: Event) -> Result<JobState, InvalidTransition> {
    use JobState::*;
    let to = match (from, event) {
        (Queued, Event::Claim) => Running,
        (Running, Event::Complete) => Succeeded,
        // A queued job completes without a solve when its content hash matches.
        (Queued, Event::Complete) => Succeeded,
        (Running, Event::Fail) => Failed,
        (Running, Event::Release) => Queued,
        (Running, Event::Orphaned { attempts }) if attempts >= MAX_ATTEMPTS => Failed,
        (Running, Event::Orphaned { .. }) => Queued,
        (Queued | Running, Event::Cancel) => Cancelled,
        _ => return Err(InvalidTransition { from, event }),
    };
    Ok(to)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip() {
        for s in JobState::ALL {
            assert_eq!(JobState::parse(s.as_str()), Some(s));
        }
        assert_eq!(JobState::parse("done"), None);
    }

    #[test]
    fn orphaned_jobs_fail_on_the_third_attempt() {
        let orphan = |attempts| transition(JobState::Running, Event::Orphaned { attempts });
        assert_eq!(orphan(1), Ok(JobState::Queued));
        assert_eq!(orphan(2), Ok(JobState::Queued));
        assert_eq!(orphan(3), Ok(JobState::Failed));
    }

    #[test]
    fn terminal_states_take_no_event() {
        let events = [
            Event::Claim,
            Event::Complete,
            Event::Fail,
            Event::Release,
            Event::Orphaned { attempts: 1 },
            Event::Cancel,
        ];
        for s in JobState::ALL.into_iter().filter(|s| s.is_terminal()) {
            for e in events {
                assert!(transition(s, e).is_err(), "{s:?} took {e:?}");
            }
        }
    }

    #[test]
    fn only_queued_jobs_are_claimed_and_only_running_ones_finish() {
        assert_eq!(
            transition(JobState::Queued, Event::Claim),
            Ok(JobState::Running)
        );
        assert!(transition(JobState::Running, Event::Claim).is_err());
        assert!(transition(JobState::Queued, Event::Fail).is_err());
        assert!(transition(JobState::Queued, Event::Release).is_err());
        assert_eq!(
            transition(JobState::Running, Event::Release),
            Ok(JobState::Queued)
        );
        assert_eq!(
            transition(JobState::Running, Event::Cancel),
            Ok(JobState::Cancelled)
        );
    }
}
