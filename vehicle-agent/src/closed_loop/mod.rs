//! A closed loop of the on-board guidance and control chain (EKF -> path following -> autopilot)
//! flown against a stepped vehicle, the simulator's `SimWorld` or the small test `plant`, with a
//! log of estimate, set-points and truth for scoring and the paper's Figure 14 (`fig14`). It sits
//! here, beside the simulator, because it reads truth; the chain it flies is the autonomy's own.

pub mod fig14;
pub mod plant;
pub mod run;
