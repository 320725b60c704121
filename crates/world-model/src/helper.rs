//! A second core for the optimizer step: one helper thread per fit that runs the step's
//! independent products beside the calling thread.
//!
//! The step's matrix products are small (tens to a few hundred microseconds each), and on the
//! machines measured waking a sleeping thread costs about as much as the work it is woken
//! for (a thread pool's `join` after a pause lost ~60 µs a call). So the helper does not sleep
//! while a fit runs: it polls its queue, yielding the core to any other thread that wants it
//! between polls, and parks only after [`IDLE_BEFORE_PARKING`] without work (between fits). Each job is the same arithmetic on either thread, so the step's
//! numbers do not depend on whether a helper ran it.
//!
//! `MEAD_FIT_THREADS=1` keeps the step on one thread (for several runs sharing the machine,
//! where the second thread buys nothing: `cargo xtask experiment --jobs N` sets it for its
//! runs); the default is two threads when the machine has at least two cores.

use std::sync::mpsc::{self, Receiver, Sender, SyncSender, TryRecvError};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// The environment variable that sets the fit's threads (1: no helper).
pub const FIT_THREADS_VAR: &str = "MEAD_FIT_THREADS";

/// How long the helper polls without work before it parks until the next job.
const IDLE_BEFORE_PARKING: Duration = Duration::from_millis(2);

/// A job for the helper.
type Job = Box<dyn FnOnce() + Send>;

/// The helper thread of one fit; dropping it ends the thread.
pub(crate) struct Helper {
    jobs: Option<Sender<Job>>,
    thread: Option<JoinHandle<()>>,
}

/// The number of threads a fit computes on: `MEAD_FIT_THREADS` when set to a positive number,
/// else two on a machine of at least two cores, else one.
pub fn fit_threads() -> usize {
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    std::env::var(FIT_THREADS_VAR)
        .ok()
        .and_then(|v| v.trim().parse::<usize>().ok())
        .filter(|&n| n > 0)
        .unwrap_or(cores.min(2))
}

impl Helper {
    /// Starts the helper thread.
    pub(crate) fn spawn() -> Self {
        let (jobs, queue) = mpsc::channel::<Job>();
        let thread = std::thread::Builder::new()
            .name("mead-fit-helper".into())
            .spawn(move || serve(&queue))
            .expect("the operating system starts a thread");
        Self {
            jobs: Some(jobs),
            thread: Some(thread),
        }
    }
}

/// The helper's loop: runs jobs as they come, polling between them, until the fit ends.
fn serve(queue: &Receiver<Job>) {
    let mut idle_since = Instant::now();
    loop {
        match queue.try_recv() {
            Ok(job) => {
                job();
                idle_since = Instant::now();
            }
            Err(TryRecvError::Empty) if idle_since.elapsed() < IDLE_BEFORE_PARKING => {
                std::thread::yield_now();
            }
            Err(TryRecvError::Empty) => match queue.recv() {
                Ok(job) => {
                    job();
                    idle_since = Instant::now();
                }
                Err(_) => return,
            },
            Err(TryRecvError::Disconnected) => return,
        }
    }
}

impl Drop for Helper {
    fn drop(&mut self) {
        drop(self.jobs.take());
        if let Some(thread) = self.thread.take() {
            // A job that panicked has already failed the step that waited for it.
            let _ = thread.join();
        }
    }
}

/// A job's result: already computed (no helper), or on its way from the helper.
pub(crate) enum Pending<R> {
    Ready(R),
    Remote(Receiver<R>),
}

impl<R> Pending<R> {
    /// The result, polling (and yielding the core) until the helper has it.
    pub fn wait(self) -> R {
        match self {
            Pending::Ready(result) => result,
            Pending::Remote(result) => loop {
                match result.try_recv() {
                    Ok(result) => return result,
                    Err(TryRecvError::Empty) => std::thread::yield_now(),
                    Err(TryRecvError::Disconnected) => {
                        panic!("the fit's helper thread failed a job")
                    }
                }
            },
        }
    }
}

/// Runs `job` on `helper` while the caller goes on, or here and now without one.
pub(crate) fn fork<R: Send + 'static>(
    helper: Option<&Helper>,
    job: impl FnOnce() -> R + Send + 'static,
) -> Pending<R> {
    let Some(jobs) = helper.and_then(|h| h.jobs.as_ref()) else {
        return Pending::Ready(job());
    };
    let (done, result): (SyncSender<R>, Receiver<R>) = mpsc::sync_channel(1);
    let sent = jobs.send(Box::new(move || {
        let _ = done.send(job());
    }));
    match sent {
        Ok(()) => Pending::Remote(result),
        // The helper thread is gone (a job of an earlier step panicked): run it here.
        Err(mpsc::SendError(job)) => {
            job();
            Pending::Remote(result)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn jobs_give_the_same_results_with_and_without_a_helper() {
        let helper = Helper::spawn();
        for n in [0u64, 1, 1000, 100_000] {
            let sum = move || (0..n).map(|i| i * i % 7).sum::<u64>();
            let remote = fork(Some(&helper), sum);
            let here = fork(None, sum).wait();
            assert_eq!(remote.wait(), here);
        }
    }

    #[test]
    fn a_parked_helper_wakes_for_the_next_job() {
        let helper = Helper::spawn();
        std::thread::sleep(IDLE_BEFORE_PARKING * 3);
        assert_eq!(fork(Some(&helper), || 6 * 7).wait(), 42);
    }
}
