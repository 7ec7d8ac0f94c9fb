//! The jobs behind the binaries, as library functions: [`demo`] records
//! demonstrations, [`train`] fits the policy model, [`track`] runs and
//! evaluates it. Each is `run(&Options, progress) -> Result<Output, JobError>`;
//! the binaries parse their arguments into `Options`, call `run`, print the
//! `Output` and exit with [`cli::exit_code`], and the tests call `run`
//! directly.
//!
//! What they share: the one error type [`JobError`] (its variant is the
//! exit code), the progress sink [`Progress`] (the binaries draw a bar from
//! it, tests pass `&mut ()`), `--map` parsing and the exit code ([`cli`]),
//! and output folders replaced whole ([`staging`]).

pub mod cli;
pub mod demo;
pub mod staging;
pub mod track;
pub mod train;

/// Why a job failed. The variant decides the exit code ([`JobError::code`]).
#[derive(Debug, thiserror::Error)]
pub enum JobError {
    /// The user's to fix (exit code 2): a bad argument, a missing, corrupt
    /// or unusable input file, an unwritable output folder. The message
    /// names the argument (`--map task9: …`) and says how to fix it.
    #[error("{0}")]
    BadInput(String),
    /// Anything else (exit code 1): the job ran and could not finish (e.g.
    /// too many demonstrations failed, a write failed half-way).
    #[error("{0}")]
    Failed(#[source] Box<dyn std::error::Error + Send + Sync>),
}

impl JobError {
    /// A [`JobError::BadInput`] with this message.
    pub fn bad(msg: impl Into<String>) -> Self {
        JobError::BadInput(msg.into())
    }

    /// A [`JobError::Failed`] with this message.
    pub fn failed(msg: impl Into<String>) -> Self {
        JobError::Failed(msg.into().into())
    }

    /// The process exit code of this error: 2 for bad input, 1 otherwise
    /// (0 is success, see [`cli::exit_code`]).
    pub fn code(&self) -> u8 {
        match self {
            JobError::BadInput(_) => 2,
            JobError::Failed(_) => 1,
        }
    }
}

impl From<crate::ControlError> for JobError {
    /// An error of the pipeline itself is a failure; the jobs map the ones
    /// that are the user's (bad configuration, unusable demonstrations) to
    /// [`JobError::BadInput`] where they arise.
    fn from(e: crate::ControlError) -> Self {
        JobError::Failed(Box::new(e))
    }
}

impl From<sim2d::SimError> for JobError {
    fn from(e: sim2d::SimError) -> Self {
        JobError::Failed(Box::new(e))
    }
}

/// What a job reports while it works, for a progress bar or a log.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Event {
    /// Work of `total` steps begins: `label` names the job and what it
    /// works on (e.g. `"demo task1"`), `unit` the steps (`"demos"`,
    /// `"fits"`, `"runs"`).
    Begin {
        /// The job and its subject.
        label: String,
        /// The number of steps.
        total: u64,
        /// What a step is, plural.
        unit: &'static str,
    },
    /// What the coming steps are (e.g. `"in_region"`, `"x K=3
    /// (cross-validation)"`), to show beside the bar.
    Doing(String),
    /// One step is done.
    Step,
    /// Something the user should know as it happens (e.g. a run that was
    /// not saved, and why).
    Note(String),
}

/// A caller-supplied sink of [`Event`]s. `()` ignores them (for tests and
/// quiet callers); any `FnMut(Event) + Send` closure is one. `Send` because
/// the track job reports from its parallel runs (through a lock).
pub trait Progress: Send {
    /// Receives one event.
    fn event(&mut self, event: Event);
}

impl Progress for () {
    fn event(&mut self, _: Event) {}
}

impl<F: FnMut(Event) + Send> Progress for F {
    fn event(&mut self, event: Event) {
        self(event);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bad_input_is_code_2_and_a_failure_code_1() {
        assert_eq!(JobError::bad("--n 0: ask for at least 1").code(), 2);
        assert_eq!(JobError::failed("3 runs failed").code(), 1);
        let e: JobError = crate::ControlError::NotReset("x".into()).into();
        assert_eq!(e.code(), 1);
        assert!(
            e.to_string().contains("controller `x` was not reset"),
            "{e}"
        );
    }

    #[test]
    fn closures_and_unit_are_sinks() {
        let mut seen = Vec::new();
        {
            let mut sink = |e: Event| seen.push(e);
            let p: &mut dyn Progress = &mut sink;
            p.event(Event::Step);
            p.event(Event::Note("n".into()));
        }
        assert_eq!(seen, [Event::Step, Event::Note("n".into())]);
        ().event(Event::Step);
    }
}
