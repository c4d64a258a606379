//! Every paper case at half the quick level's resolution
//! ([`Level::Coarse`]: about 5 particles across the narrowest gap, the
//! steps' inlet channel at S/5): it must run to its end without a
//! non-finite value, a particle in a wall or a particle lost (the mass
//! balance), its density within the weakly compressible 1 %; its own
//! metrics are reported beside that, to say how large its error is there.

use crate::cases::{cylinder, open_channel, step};
use crate::registry::{Case, Level, Outcome};
use std::error::Error;
use std::path::Path;

/// A paper case at the coarse level.
pub struct Coarse {
    name: &'static str,
    description: &'static str,
    case: &'static dyn Case,
}

/// The open channel at Re = 10, 16 across.
pub static OPEN_CHANNEL_RE10: Coarse = Coarse {
    name: "coarse-open-channel-re10",
    description: "open-channel-re10 at 16 across: runs to its end healthy; its MSEP and profiles reported",
    case: &open_channel::RE10,
};

/// The open channel at Re = 100, 16 across.
pub static OPEN_CHANNEL_RE100: Coarse = Coarse {
    name: "coarse-open-channel-re100",
    description: "open-channel-re100 at 16 across: runs to its end healthy; its MSEP and profiles reported",
    case: &open_channel::RE100,
};

/// The cylinder's start-up at D/Δx = 8.
pub static CYLINDER: Coarse = Coarse {
    name: "coarse-cylinder-re200",
    description: "cylinder-re200's start-up at D/Δx = 8: runs to its end healthy; its C_D reported",
    case: &cylinder::CASE,
};

/// The step at Re = 100, S/5.
pub static STEP_RE100: Coarse = Coarse {
    name: "coarse-backward-facing-step-re100",
    description:
        "backward-facing-step-re100 at S/5: runs to its end healthy; x_r/S, profiles and mass reported",
    case: &step::RE100,
};

/// The step at Re = 389, S/5.
pub static STEP_RE389: Coarse = Coarse {
    name: "coarse-backward-facing-step-re389",
    description:
        "backward-facing-step-re389 at S/5: runs to its end healthy; x_r/S, profiles and mass reported",
    case: &step::RE389,
};

impl Case for Coarse {
    fn name(&self) -> &'static str {
        self.name
    }

    fn description(&self) -> &'static str {
        self.description
    }

    /// The case at [`Level::Coarse`], whatever `level` says.
    fn run(&self, _level: Level, out: &Path) -> Result<Outcome, Box<dyn Error>> {
        self.case.run(Level::Coarse, out)
    }

    fn smoke(&self, _level: Level) -> Result<(), Box<dyn Error>> {
        self.case.smoke(Level::Coarse)
    }
}
