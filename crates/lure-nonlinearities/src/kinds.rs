//! The type-level split between memoryless elements and elements with memory.
//!
//! [`Element`] holds any catalogue element. [`Element::classify`] turns it into either a
//! [`Memoryless`] element — a function $y = f(x)$ that always has a sector — or a
//! [`WithMemory`] element, whose output depends on an explicit [`State`] and which has no
//! sector at all (the method does not exist on the type).

use crate::element::{Element, Sector};
use crate::state::{Direction, Guard, State};

/// The behaviour common to every element.
pub trait Nonlinearity {
    /// The element itself.
    fn element(&self) -> &Element;

    /// Whether $f(-x) = -f(x)$.
    fn is_odd(&self) -> bool {
        self.element().is_odd()
    }

    /// Kinks and jumps of the characteristic within $[-a, a]$.
    fn breakpoints(&self, a: f64) -> Vec<f64> {
        self.element().breakpoints(a)
    }
}

/// A single-valued static element $y = f(x)$.
pub trait StaticNonlinearity: Nonlinearity {
    /// $f(x)$.
    fn eval(&self, x: f64) -> f64;
    /// The sector $[k_1, k_2]$ with $k_1x^2 \le xf(x) \le k_2x^2$.
    fn sector(&self) -> Sector;
}

/// An element whose output depends on the direction of travel.
pub trait HystereticNonlinearity: Nonlinearity {
    /// The state consistent with input `x` at rest.
    fn initial_state(&self, x: f64) -> State;
    /// Output in state `s` at input `x`.
    fn output(&self, s: &State, x: f64) -> f64;
    /// The guards active in state `s`.
    fn guards(&self, s: &State) -> Vec<Guard>;
    /// Applies the switch at a level reached travelling in `dir`.
    fn cross(&self, s: &mut State, dir: Direction);
    /// Applies a reversal of the input at `x`.
    fn reverse(&self, s: &mut State, x: f64);
}

/// A memoryless element (always has a sector).
#[derive(Debug, Clone, PartialEq)]
pub struct Memoryless(Element);

/// An element with memory (has no sector).
#[derive(Debug, Clone, PartialEq)]
pub struct WithMemory(Element);

/// The two classes.
#[derive(Debug, Clone, PartialEq)]
pub enum Classified {
    /// $y = f(x)$.
    Memoryless(Memoryless),
    /// Output depends on history.
    WithMemory(WithMemory),
}

impl Element {
    /// Splits by class.
    pub fn classify(self) -> Classified {
        if self.has_memory() {
            Classified::WithMemory(WithMemory(self))
        } else {
            Classified::Memoryless(Memoryless(self))
        }
    }
}

impl Nonlinearity for Memoryless {
    fn element(&self) -> &Element {
        &self.0
    }
}

impl Nonlinearity for WithMemory {
    fn element(&self) -> &Element {
        &self.0
    }
}

impl StaticNonlinearity for Memoryless {
    fn eval(&self, x: f64) -> f64 {
        self.0.characteristic(x)
    }

    fn sector(&self) -> Sector {
        // A memoryless element always has one (`Element::sector` is `None` only with memory).
        self.0.sector().unwrap_or(Sector { k1: f64::NEG_INFINITY, k2: f64::INFINITY })
    }
}

impl HystereticNonlinearity for WithMemory {
    fn initial_state(&self, x: f64) -> State {
        self.0.initial_state(x)
    }
    fn output(&self, s: &State, x: f64) -> f64 {
        self.0.output(s, x)
    }
    fn guards(&self, s: &State) -> Vec<Guard> {
        self.0.guards(s)
    }
    fn cross(&self, s: &mut State, dir: Direction) {
        self.0.cross(s, dir)
    }
    fn reverse(&self, s: &mut State, x: f64) {
        self.0.reverse(s, x)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn classes() {
        match Element::saturation(2.0, 1.0).unwrap().classify() {
            Classified::Memoryless(m) => {
                assert_eq!(m.eval(5.0), 2.0);
                assert_eq!(m.sector(), Sector { k1: 0.0, k2: 2.0 });
            }
            Classified::WithMemory(_) => panic!("saturation has no memory"),
        }
        match Element::backlash(1.0, 0.4).unwrap().classify() {
            Classified::WithMemory(b) => {
                let mut s = b.initial_state(0.0);
                assert_eq!(b.output(&s, 0.0), 0.0);
                b.cross(&mut s, Direction::Rising);
                assert_eq!(b.output(&s, 1.0), 0.8);
            }
            Classified::Memoryless(_) => panic!("backlash has memory"),
        }
    }
}
