//! Feedback delay (§7.2.4: τ = 58 ms): the controller sees the state as it was `delay` seconds ago.
//!
//! States are recorded at the control rate; a delay that is not a whole number of control steps
//! is read by linear interpolation between the two neighbouring samples. Before t = 0 the history
//! is the initial state.

use nalgebra::SVector;

/// Ring buffer of past states, sized at construction (no allocation while stepping).
#[derive(Debug, Clone, PartialEq)]
pub struct DelayLine<const N: usize> {
    buf: Vec<SVector<f64, N>>,
    head: usize,
    /// Delay in control steps (may be fractional).
    steps: f64,
}

impl<const N: usize> DelayLine<N> {
    pub fn new(delay: f64, dt: f64, initial: SVector<f64, N>) -> Self {
        let steps = (delay / dt).max(0.0);
        let len = steps.ceil() as usize + 2;
        DelayLine {
            buf: vec![initial; len],
            head: 0,
            steps,
        }
    }

    /// Record the state at the current control instant.
    pub fn push(&mut self, state: SVector<f64, N>) {
        self.head = (self.head + 1) % self.buf.len();
        self.buf[self.head] = state;
    }

    /// The state `delay` seconds before the most recent sample.
    pub fn delayed(&self) -> SVector<f64, N> {
        let len = self.buf.len();
        let whole = self.steps.floor() as usize;
        let frac = self.steps - whole as f64;
        let newer = self.buf[(self.head + len - whole) % len];
        if frac == 0.0 {
            return newer;
        }
        let older = self.buf[(self.head + len - whole - 1) % len];
        newer * (1.0 - frac) + older * frac
    }
}
