//! The catalogue of hard nonlinearities for lure.
//!
//! | kind | characteristic | sector |
//! |---|---|---|
//! | `saturation` | $y = K\\,\operatorname{clamp}(x, -S, S)$ | $[0, K]$ |
//! | `deadzone` | $y = K(x - \delta\operatorname{sgn}x)$ for $\lvert x\rvert > \delta$, else 0 | $[0, K]$ |
//! | `relay` | $y \in \\{-M, 0, M\\}$, dead zone $\delta$, hysteresis $h$ | $[0, M/\delta]$ for $h = 0$; none for $h > 0$ |
//! | `backlash` | play operator of total gap $b$ and slope $K$ | none (memory) |
//! | `coulomb` | $y = F\operatorname{sgn}x + cx$ | $[c, \infty)$ |
//! | `quantizer` | $y = q\operatorname{round}(x/q)$ | $[0, 2]$ |
//! | `square_law` | $y = c\\,x\lvert x\rvert$ | $[0, \infty)$ |
//! | `cubic` | $y = cx^3$ | $[0, \infty)$ |
//! | `custom` | an expression in `x` | estimated |
//!
//! A sector $[k_1, k_2]$ means $k_1x^2 \le x f(x) \le k_2 x^2$ for all $x$.
//! Elements with memory ([`Element::has_memory`]) carry an explicit [`State`] and report the
//! [`Guard`]s at which it switches. [`Element::classify`] splits an element into the
//! [`Memoryless`] type (with a sector) and the [`WithMemory`] type (without one).
//!
//! ```
//! use lure_nonlinearities::Element;
//! let sat = Element::from_inline("saturation(slope=2, breakpoint=1.5)")?;
//! assert_eq!(sat.eval(1.0), Some(2.0));
//! assert_eq!(sat.eval(10.0), Some(3.0));
//! assert_eq!(sat.sector().map(|s| s.k2), Some(2.0));
//! # Ok::<(), lure_nonlinearities::NlError>(())
//! ```

pub mod element;
pub mod error;
pub mod kinds;
pub mod params;
pub mod state;

pub use element::{Custom, Element, Kind, Sector};
pub use error::NlError;
pub use kinds::{Classified, HystereticNonlinearity, Memoryless, Nonlinearity, StaticNonlinearity, WithMemory};
pub use params::ParamValue;
pub use state::{Direction, Guard, State};
