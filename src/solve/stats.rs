//! The integrator's work counters.

/// Work counters, summed over steps.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct StepStats {
    pub steps: u64,
    pub residuals: u64,
    pub jacobians: u64,
    pub splits: u64,
    /// Steps whose Newton iteration failed even at the smallest split; the state was held.
    pub failures: u64,
    /// Post-step projections onto the system's admissible set (`ImplicitSystem::project`).
    pub projections: u64,
}

impl std::ops::AddAssign<&StepStats> for StepStats {
    fn add_assign(&mut self, o: &StepStats) {
        self.steps += o.steps;
        self.residuals += o.residuals;
        self.jacobians += o.jacobians;
        self.splits += o.splits;
        self.failures += o.failures;
        self.projections += o.projections;
    }
}
