//! Progress on stderr for the commands that take seconds (`verify`, `measure`), shown only
//! once a run has taken 2 s, so quick runs print nothing extra. On a terminal it is a bar; in a
//! log (stderr not a terminal) it is a line per stage, and one every 10 s while a stage lasts.

use std::io::IsTerminal;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use sdf_normals::gpu::Progress;

/// Runs shorter than this print no progress.
const QUIET_FOR: Duration = Duration::from_secs(2);
/// In a log, a stage that lasts says so this often.
const HEARTBEAT: Duration = Duration::from_secs(10);

struct State {
    stage: String,
    done: u64,
    total: u64,
    last_line: Option<Instant>,
    finished: bool,
}

pub struct Reporter {
    command: &'static str,
    start: Instant,
    bar: Option<ProgressBar>,
    state: Arc<Mutex<State>>,
}

impl Reporter {
    /// A reporter for `command`; `quiet` prints nothing at all.
    pub fn new(command: &'static str, quiet: bool) -> Reporter {
        let start = Instant::now();
        let state = Arc::new(Mutex::new(State {
            stage: String::new(),
            done: 0,
            total: 0,
            last_line: None,
            finished: quiet,
        }));
        let terminal = std::io::stderr().is_terminal();
        let bar = (terminal && !quiet).then(|| {
            let bar = ProgressBar::with_draw_target(Some(1), ProgressDrawTarget::hidden());
            if let Ok(style) =
                ProgressStyle::with_template("{spinner} {msg:<36} [{bar:30}] {pos}/{len} {elapsed}")
            {
                bar.set_style(style.progress_chars("=> "));
            }
            bar
        });
        // A stage can run long without a step: the clock, not the steps, decides when to show.
        if !quiet {
            let (state, bar) = (Arc::clone(&state), bar.clone());
            std::thread::spawn(move || {
                std::thread::sleep(QUIET_FOR.saturating_sub(start.elapsed()));
                if let Some(bar) = bar {
                    if !state.lock().map(|s| s.finished).unwrap_or(true) {
                        bar.set_draw_target(ProgressDrawTarget::stderr());
                        bar.enable_steady_tick(Duration::from_millis(120));
                    }
                    return;
                }
                loop {
                    let Ok(mut s) = state.lock() else { return };
                    if s.finished {
                        return;
                    }
                    let due = s.last_line.is_none_or(|t| t.elapsed() >= HEARTBEAT);
                    if due {
                        eprintln!("{}", line(command, start, &s));
                        s.last_line = Some(Instant::now());
                    }
                    drop(s);
                    std::thread::sleep(Duration::from_millis(250));
                }
            });
        }
        Reporter {
            command,
            start,
            bar,
            state,
        }
    }
}

fn line(command: &str, start: Instant, s: &State) -> String {
    let steps = if s.total > 1 {
        format!(" {}/{}", s.done, s.total)
    } else {
        String::new()
    };
    format!(
        "sdf-normals {command}: {}{steps} ({:.0} s)",
        if s.stage.is_empty() {
            "starting"
        } else {
            &s.stage
        },
        start.elapsed().as_secs_f64()
    )
}

impl Progress for Reporter {
    fn stage(&self, name: &str, total: u64) {
        if let Some(bar) = &self.bar {
            // Position first: the ticker thread may draw between the calls, and 0 fits any
            // length.
            bar.set_position(0);
            bar.set_length(total);
            bar.set_message(name.to_string());
        }
        let Ok(mut s) = self.state.lock() else { return };
        s.stage = name.to_string();
        s.done = 0;
        s.total = total;
        // In a log, a new stage is a line of its own once the run has shown anything.
        if self.bar.is_none() && !s.finished && self.start.elapsed() >= QUIET_FOR {
            eprintln!("{}", line(self.command, self.start, &s));
            s.last_line = Some(Instant::now());
        }
    }

    fn advance(&self, n: u64) {
        if let Some(bar) = &self.bar {
            bar.inc(n);
        }
        if let Ok(mut s) = self.state.lock() {
            s.done += n;
        }
    }

    /// The run is over: the bar goes, no more lines.
    fn finish(&self) {
        if let Ok(mut s) = self.state.lock() {
            s.finished = true;
        }
        if let Some(bar) = &self.bar {
            bar.finish_and_clear();
        }
    }
}
