//! `cargo run --release -p xtask -- timings`: wall-clock medians of lure's headline workloads,
//! printed as JSON for `bench/compare.py` (which times the same work in python-control and SciPy
//! in the same run). Criterion benches in each crate are the detailed measurements.

use anyhow::Result;
use lure_descfn::{describing_function, predict, Method};
use lure_lti::Tf;
use lure_nonlinearities::Element;
use std::time::Instant;

fn median<T>(reps: usize, mut f: impl FnMut() -> T) -> f64 {
    let mut v: Vec<f64> = (0..reps)
        .map(|_| {
            let t = Instant::now();
            std::hint::black_box(f());
            t.elapsed().as_secs_f64()
        })
        .collect();
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn stable(n: usize) -> nalgebra::DMatrix<f64> {
    let mut s: u64 = 0x9E37_79B9_7F4A_7C15 ^ n as u64;
    let m = nalgebra::DMatrix::from_fn(n, n, |_, _| {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    });
    let shift = (0..n).map(|i| m.row(i).iter().map(|v| v.abs()).sum::<f64>()).fold(0.0, f64::max) + 1.0;
    m - nalgebra::DMatrix::identity(n, n) * shift
}

/// Runs the workloads and prints one JSON object.
pub fn run() -> Result<()> {
    let sat = Element::saturation(1.0, 1.0)?;
    let amps: Vec<f64> = (0..10_000).map(|k| 1.0 + 9.0 * k as f64 / 9_999.0).collect();
    let t_num = median(21, || lure_descfn::sweep(&sat, &amps, Method::Numeric));
    let t_num_serial = median(21, || {
        amps.iter().map(|&a| describing_function(&sat, a, Method::Numeric)).collect::<Result<Vec<_>, _>>()
    });
    let t_ana = median(51, || {
        amps.iter().map(|&a| describing_function(&sat, a, Method::Analytic)).collect::<Result<Vec<_>, _>>()
    });
    let num = lure_descfn::sweep(&sat, &amps, Method::Numeric)?;
    let max_err = amps
        .iter()
        .zip(&num)
        .map(|(&a, n)| describing_function(&sat, a, Method::Analytic).map(|x| (x - n).norm()).unwrap_or(f64::NAN))
        .fold(0.0, f64::max);
    let g3 = Tf::new(&[12.0], &[1.0, 3.0, 2.0, 0.0])?;
    let t_pred = median(201, || predict(&g3, &sat));
    let g4 = Tf::new(&[6.0], &[1.0, 3.0, 2.0, 0.0])?;
    let relay = Element::relay(1.0, 0.0, 0.2)?;
    let lc = predict(&g4, &relay)?.limit_cycles.remove(0);
    let opts = lure_sim::SimOptions { t_end: 60.0, dt: Some(0.05), ..Default::default() };
    let t_ex4 = median(11, || {
        let tr = lure_sim::simulate(&g4, &relay, &opts);
        let o = lure_orbit::relay_orbit(&g4, &relay, std::f64::consts::PI / lc.frequency, 1.0);
        (tr.map(|t| t.oscillation(0.25)), o)
    });
    let t_ex4_sim = median(11, || lure_sim::simulate(&g4, &relay, &opts));
    let t_ex4_shooting = median(11, || lure_orbit::find_orbit(&g4, &relay, lc.amplitude, lc.frequency, lc.n));
    let t_sector = {
        let g = Tf::new(&[1.0], &[1.0, 3.0, 3.0, 1.0])?;
        let s = lure_sector::SectorBounds::new(0.0, 5.0)?;
        median(101, || (lure_sector::circle(&g, s), lure_sector::popov(&g, s), lure_sector::hurwitz_sector(&g)))
    };
    let osc = lure_sim::simulate(&g4, &relay, &opts)?.oscillation(0.25).map(|o| o.amplitude).unwrap_or(f64::NAN);
    let sys = lure_phaseplane::ExprSystem::parse("x2", "-x2 - 10*sin(x1)")?;
    let w = lure_phaseplane::Window::new([-7.0, 7.0], [-6.0, 6.0])?;
    let starts: Vec<[f64; 2]> =
        (0..1000).map(|k| [-6.0 + 12.0 * (k % 40) as f64 / 39.0, -5.0 + 10.0 * (k / 40) as f64 / 24.0]).collect();
    let topts = lure_phaseplane::TrajectoryOptions {
        duration: 20.0,
        stop_at_window: false,
        samples_per_step: 1,
        ode: lure_ode::Options { rtol: 1e-8, atol: 1e-8, ..Default::default() },
        field_scale: 1.0,
        max_switches: 100_000,
    };
    use rayon::prelude::*;
    let t_portrait = median(5, || {
        starts
            .par_iter()
            .map(|&x0| lure_phaseplane::trajectory(&sys, &w, 0.0, x0, &topts))
            .collect::<Result<Vec<_>, _>>()
    });
    // Answers to compare with the peers: final states of five trajectories, the Example 3
    // cycle, and for each Lyapunov size the normalised residual, trace(P) and ||P||_F.
    let finals: Vec<String> = [0usize, 137, 500, 801, 999]
        .iter()
        .map(|&k| {
            let tr = lure_phaseplane::trajectory(&sys, &w, 0.0, starts[k], &topts)?;
            let x = tr.x.last().copied().unwrap_or([f64::NAN; 2]);
            Ok(format!("[{k}, {}, {}]", x[0], x[1]))
        })
        .collect::<Result<_>>()?;
    let lc3 = predict(&g3, &sat)?.limit_cycles.remove(0);
    // Growth: the portrait on 1 and 2 threads, and 250 ... 2000 trajectories.
    let pool = |n: usize| rayon::ThreadPoolBuilder::new().num_threads(n).build();
    let (sys_r, w_r, topts_r, starts_r) = (&sys, &w, &topts, &starts);
    let portrait_of = move |m: usize| {
        let st: Vec<[f64; 2]> = (0..m).map(|k| starts_r[k % 1000]).collect();
        move || {
            st.par_iter()
                .map(|&x0| lure_phaseplane::trajectory(sys_r, w_r, 0.0, x0, topts_r))
                .collect::<Result<Vec<_>, _>>()
        }
    };
    let t_portrait_1t = pool(1)?.install(|| median(3, portrait_of(1000)));
    let t_portrait_2t = pool(2)?.install(|| median(3, portrait_of(1000)));
    let growth_portrait: Vec<String> =
        [250usize, 500, 1000, 2000].iter().map(|&m| format!("\"{m}\": {}", median(3, portrait_of(m)))).collect();
    let mut lyap = Vec::new();
    let mut lyap_answers = Vec::new();
    for n in [10usize, 50, 200, 500] {
        let a = stable(n);
        let q = nalgebra::DMatrix::identity(n, n);
        let reps = if n >= 200 { 3 } else { 21 };
        lyap.push(format!("\"{n}\": {}", median(reps, || lure_lyapunov::solve_continuous(&a, &q))));
        let s = lure_lyapunov::solve_continuous(&a, &q)?;
        lyap_answers.push(format!(
            "\"{n}\": {{\"residual\": {}, \"trace\": {}, \"norm\": {}}}",
            s.residual,
            s.p.trace(),
            s.p.norm()
        ));
    }
    let growth_lyap: Vec<String> = [25usize, 50, 100, 200, 400]
        .iter()
        .map(|&n| {
            let (a, q) = (stable(n), nalgebra::DMatrix::identity(n, n));
            format!("\"{n}\": {}", median(if n >= 200 { 3 } else { 9 }, || lure_lyapunov::solve_continuous(&a, &q)))
        })
        .collect();
    let fopdt = Tf::new(&[1.0], &[1.0, 1.0])?.with_delay(1.0)?;
    let relay_test = lure_design::autotune::RelayTest { amplitude: 1.0, hysteresis: 0.0, t_end: None };
    let t_autotune = median(5, || lure_design::autotune::autotune(&fopdt, &relay_test));
    let tuned = lure_design::autotune::autotune(&fopdt, &relay_test)?;
    println!(
        "{{\"df_numeric_10k\": {t_num}, \"df_numeric_10k_serial\": {t_num_serial}, \"df_numeric_max_error\": {max_err}, \"df_analytic_10k\": {t_ana}, \"predict_example3\": {t_pred}, \"example3_amplitude\": {}, \"example3_frequency\": {}, \"example4_sim_and_orbit\": {t_ex4}, \"example4_sim_amplitude\": {osc}, \"example4_sim\": {t_ex4_sim}, \"example4_shooting\": {t_ex4_shooting}, \"sector_full\": {t_sector}, \"portrait_1000\": {t_portrait}, \"portrait_1000_1thread\": {t_portrait_1t}, \"portrait_1000_2threads\": {t_portrait_2t}, \"portrait_growth\": {{{}}}, \"portrait_finals\": [{}], \"lyap\": {{{}}}, \"lyap_answers\": {{{}}}, \"lyap_growth\": {{{}}}, \"autotune_fopdt\": {t_autotune}, \"autotune_fopdt_amplitude\": {}, \"autotune_fopdt_period\": {}, \"threads\": {}}}",
        lc3.amplitude,
        lc3.frequency,
        growth_portrait.join(", "),
        finals.join(", "),
        lyap.join(", "),
        lyap_answers.join(", "),
        growth_lyap.join(", "),
        tuned.amplitude,
        tuned.period,
        rayon::current_num_threads()
    );
    Ok(())
}
