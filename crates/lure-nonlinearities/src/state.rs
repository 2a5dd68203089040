//! State of elements with memory, and the switching guards a simulator locates as events.
//!
//! An element with memory is driven by a continuous input. Between switching events its output
//! is a smooth function of the input for a fixed [`State`]; a switch happens when the input
//! reaches a level in a given direction ([`Guard::Level`]) or, for backlash in contact, when
//! the input reverses ([`Guard::Reversal`]). A simulator finds the instant of each guard as a
//! root on its dense output and applies [`Element::cross`] or [`Element::reverse`] there.

use crate::element::Element;

/// The explicit, cloneable state of an element.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum State {
    /// A memoryless element.
    Memoryless,
    /// A relay with hysteresis: the current level, $-1$, $0$ or $+1$ (times $M$).
    Relay {
        /// Level in $\\{-1, 0, 1\\}$.
        level: i8,
    },
    /// Backlash: the held output and the contact mode ($+1$ driving upward, $-1$ driving
    /// downward, $0$ in the gap).
    Backlash {
        /// Held output (meaningful when `mode == 0`).
        y: f64,
        /// Contact mode.
        mode: i8,
    },
}

/// Direction of travel of the input.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Direction {
    /// Increasing input.
    Rising,
    /// Decreasing input.
    Falling,
}

/// A condition under which the element's state changes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Guard {
    /// The input reaches `level` travelling in `direction`.
    Level {
        /// The input level.
        level: f64,
        /// The direction of travel that triggers it.
        direction: Direction,
    },
    /// The input's direction of travel reverses (its derivative crosses zero from this sign).
    Reversal {
        /// The direction of travel before the reversal.
        from: Direction,
    },
}

impl Element {
    /// [`Element::initial_state`] for a finite `x`.
    ///
    /// # Errors
    /// [`crate::NlError::InvalidValue`] naming the input when `x` is NaN or infinite.
    pub fn try_initial_state(&self, x: f64) -> Result<State, crate::NlError> {
        if !x.is_finite() {
            return Err(crate::NlError::InvalidValue {
                kind: self.kind().name(),
                param: "initial input",
                requirement: "finite",
                value: x,
            });
        }
        Ok(self.initial_state(x))
    }

    /// The state consistent with input `x` for an element at rest: a relay at the level the
    /// input forces (at $0$ inside the band where both are possible, or at the sign of `x` for
    /// a two-level relay); backlash with its output the value nearest $0$ within the gap.
    ///
    /// A non-finite `x` gives the state of an element at rest near $0$; use
    /// [`Element::try_initial_state`] to have it rejected.
    pub fn initial_state(&self, x: f64) -> State {
        match self {
            Element::Relay { deadzone, hysteresis, .. } if self.has_memory() => {
                let on = deadzone + hysteresis;
                let level = if x >= on {
                    1
                } else if x <= -on {
                    -1
                } else if *deadzone == 0.0 {
                    if x >= 0.0 {
                        1
                    } else {
                        -1
                    }
                } else {
                    0
                };
                State::Relay { level }
            }
            Element::Backlash { slope, gap } if self.has_memory() => {
                // max/min rather than clamp: a NaN bound must not panic (it leaves y = 0).
                let y = 0f64.max(slope * (x - gap / 2.0)).min(slope * (x + gap / 2.0));
                State::Backlash { y, mode: 0 }
            }
            _ => State::Memoryless,
        }
    }

    /// The guards active in state `s`: the level-and-direction conditions, and for backlash in
    /// contact the reversal of the input.
    pub fn guards(&self, s: &State) -> Vec<Guard> {
        let mut g = Vec::new();
        for direction in [Direction::Rising, Direction::Falling] {
            if let Some(level) = self.next_switch(s, direction) {
                g.push(Guard::Level { level, direction });
            }
        }
        if let State::Backlash { mode, .. } = s {
            match mode {
                1 => g.push(Guard::Reversal { from: Direction::Rising }),
                -1 => g.push(Guard::Reversal { from: Direction::Falling }),
                _ => {}
            }
        }
        g
    }

    /// The input level at which the state next changes when the input travels in `dir`
    /// (`None` when it does not change in that direction).
    pub fn next_switch(&self, s: &State, dir: Direction) -> Option<f64> {
        match (self, s) {
            (Element::Relay { deadzone, hysteresis, .. }, State::Relay { level }) => {
                let (d, h) = (*deadzone, *hysteresis);
                match (level, dir) {
                    (1, Direction::Falling) => Some(d - h),
                    (0, Direction::Rising) => Some(d + h),
                    (0, Direction::Falling) => Some(-(d + h)),
                    (-1, Direction::Rising) => Some(h - d),
                    _ => None,
                }
            }
            (Element::Backlash { slope, gap }, State::Backlash { y, mode: 0 }) => match dir {
                Direction::Rising => Some(y / slope + gap / 2.0),
                Direction::Falling => Some(y / slope - gap / 2.0),
            },
            _ => None,
        }
    }

    /// Applies the switch that happens when the input reaches `level` travelling in `dir`
    /// (as returned by [`Element::next_switch`]).
    pub fn cross(&self, s: &mut State, dir: Direction) {
        match (self, &mut *s) {
            (Element::Relay { deadzone, .. }, State::Relay { level }) => {
                let two_level = *deadzone == 0.0;
                *level = match (*level, dir) {
                    (1, Direction::Falling) => {
                        if two_level {
                            -1
                        } else {
                            0
                        }
                    }
                    (0, Direction::Rising) => 1,
                    (0, Direction::Falling) => -1,
                    (-1, Direction::Rising) => {
                        if two_level {
                            1
                        } else {
                            0
                        }
                    }
                    (l, _) => l,
                };
            }
            (Element::Backlash { .. }, State::Backlash { mode, .. }) if *mode == 0 => {
                *mode = if dir == Direction::Rising { 1 } else { -1 };
            }
            _ => {}
        }
    }

    /// Applies a reversal of the input at value `x` (backlash leaves contact and holds).
    pub fn reverse(&self, s: &mut State, x: f64) {
        if let State::Backlash { y, mode } = s {
            if *mode != 0 {
                *y = self.output(&State::Backlash { y: *y, mode: *mode }, x);
                *mode = 0;
            }
        }
    }

    /// Moves the input monotonically from `from` to `to`, applying every switch on the way
    /// (at most a few per call: the relay has three levels, backlash two modes).
    pub fn advance(&self, s: &mut State, from: f64, to: f64) {
        if to == from {
            return;
        }
        let dir = if to > from { Direction::Rising } else { Direction::Falling };
        // A reversal relative to the previous motion.
        if let State::Backlash { mode, .. } = s {
            let opposite = (*mode == 1 && dir == Direction::Falling) || (*mode == -1 && dir == Direction::Rising);
            if opposite {
                self.reverse(s, from);
            }
        }
        for _ in 0..4 {
            match self.next_switch(s, dir) {
                Some(level)
                    if (dir == Direction::Rising && level <= to) || (dir == Direction::Falling && level >= to) =>
                {
                    self.cross(s, dir)
                }
                _ => break,
            }
        }
    }
}
