//! Solve one problem of the model family (docs/formulation.md §8) given on the command
//! line, print its result and the wall time of the solve, and optionally write the
//! solution as JSON (`Solution::to_json`). The `adsm` CLI has no `--model` yet; this
//! example is what `benches/compare_ipopt_models.py` runs against IPOPT.
//!
//! Run: `cargo run --release --example solve_model -- --model MODEL [--k K] [--c C]
//! [--alpha A] [--speed V] [--step-length L] [--l0 L0] [--free k,l0] [--n-ds N]
//! [--n-ss N] [--method interior-point|sqp] [--repeat R] [--init FILE.json] [--out FILE.json] [--verbose 1]`
//!
//! MODEL is `adsm`, `kelvin-voigt` (contact rate fixed), `kelvin-voigt-free` (contact
//! rate free), `minimal-biped` or `slip`. Options a model does not read are refused
//! (the library's `ModelChoice`: `--k`/`--c` for the minimal biped, `--c` for the
//! SLIP, `--free`/`--l0` for all but the SLIP). `--repeat R` solves the same problem
//! R times in this process (default 1) and prints each solve's wall time: the first
//! is the solve of a fresh process, the later ones reuse what the library keeps
//! between solves. `--init` warm-starts every solve from a solution file of the same
//! model (its trajectory; its multipliers where they fit the problem); a free
//! parameter starts at the problem's value (`--k`, `--l0`), not the file's. The JSON
//! is the last solve's. The last line of the output,
//! `RESULT {...}`, is one JSON object for scripts.

use adsm::model::ModelChoice;
use adsm::{solve, Method, Params, Settings, Solution};
use std::time::Instant;

fn usage() -> ! {
    eprintln!(
        "usage: solve_model --model adsm|kelvin-voigt|kelvin-voigt-free|minimal-biped|slip \
         [--k K] [--c C] [--alpha A] [--speed V] [--step-length L] [--l0 L0] [--free k,l0] \
         [--n-ds N] [--n-ss N] [--method interior-point|sqp] [--repeat R] [--init FILE.json] \
         [--out FILE.json] [--verbose 1]"
    );
    std::process::exit(64)
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let mut opt = std::collections::HashMap::<String, String>::new();
    let mut i = 0;
    while i < args.len() {
        let a = &args[i];
        if a == "-h" || a == "--help" {
            usage();
        }
        let Some(name) = a.strip_prefix("--") else {
            eprintln!("unexpected argument {a}");
            usage()
        };
        let Some(v) = args.get(i + 1) else {
            eprintln!("--{name} needs a value");
            usage()
        };
        const KNOWN: [&str; 16] = [
            "model",
            "k",
            "c",
            "alpha",
            "speed",
            "step-length",
            "l0",
            "free",
            "n-ds",
            "n-ss",
            "method",
            "repeat",
            "out",
            "max-time",
            "init",
            "verbose",
        ];
        if !KNOWN.contains(&name) {
            eprintln!("unknown option --{name}");
            usage();
        }
        opt.insert(name.to_string(), v.clone());
        i += 2;
    }
    let num = |name: &str| -> Option<f64> {
        opt.get(name).map(|v| {
            v.parse::<f64>().unwrap_or_else(|_| {
                eprintln!("--{name} {v}: not a number");
                std::process::exit(64)
            })
        })
    };
    let count = |name: &str, default: usize| -> usize {
        opt.get(name).map_or(default, |v| {
            v.parse::<usize>().unwrap_or_else(|_| {
                eprintln!("--{name} {v}: not a count");
                std::process::exit(64)
            })
        })
    };

    let model_arg = opt.get("model").map(String::as_str).unwrap_or("adsm");
    let (name, contact_rate) = match model_arg {
        "kelvin-voigt-free" => ("kelvin-voigt", Some("free".to_string())),
        "kelvin-voigt" => ("kelvin-voigt", None),
        other => (other, None),
    };
    let choice = ModelChoice {
        name: Some(name.to_string()),
        contact_rate,
        l0: num("l0"),
        free: opt
            .get("free")
            .map(|f| {
                f.split(',')
                    .map(str::trim)
                    .filter(|s| !s.is_empty())
                    .map(String::from)
                    .collect()
            })
            .unwrap_or_default(),
        k_given: opt.contains_key("k"),
        c_given: opt.contains_key("c"),
    };
    let mut b = Params::builder();
    if let Some(v) = num("speed") {
        b = b.speed(v);
    }
    b = b.step_length_opt(num("step-length"));
    if let Some(v) = num("alpha") {
        b = b.alpha(v);
    }
    if let Some(v) = num("k") {
        b = b.k(v);
    }
    if let Some(v) = num("c") {
        b = b.c(v);
    }
    b = b.mesh(count("n-ds", 20), count("n-ss", 40));
    // the model needs L_max (the SLIP's default L₀): resolve it against the builder's
    let l_max = b.clone().build().map(|p| p.l_max).unwrap_or(1.21);
    let model = choice.resolve(l_max).unwrap_or_else(|e| {
        eprintln!("{e}");
        std::process::exit(64)
    });
    let p = b.model(model).build().unwrap_or_else(|e| {
        eprintln!("{e}");
        std::process::exit(64)
    });
    let mut st = Settings::default();
    match opt.get("method").map(String::as_str) {
        None | Some("interior-point") => st.method = Method::InteriorPoint,
        Some("sqp") => st.method = Method::Sqp,
        Some(m) => {
            eprintln!("--method {m}: interior-point or sqp");
            usage()
        }
    }
    if let Some(v) = num("max-time") {
        st.max_time = v;
    }
    st.verbose = num("verbose").is_some_and(|v| v != 0.0);

    let init = opt.get("init").map(|path| {
        let text = std::fs::read_to_string(path).unwrap_or_else(|e| {
            eprintln!("{path}: {e}");
            std::process::exit(1)
        });
        Solution::from_json(&text).unwrap_or_else(|e| {
            eprintln!("{path}: {e}");
            std::process::exit(1)
        })
    });
    let repeat = count("repeat", 1).max(1);
    let mut walls = Vec::with_capacity(repeat);
    let mut last = None;
    for _ in 0..repeat {
        let t0 = Instant::now();
        let s = solve(&p, &st, init.as_ref()).unwrap_or_else(|e| {
            eprintln!("{e}");
            std::process::exit(1)
        });
        let wall = t0.elapsed().as_secs_f64();
        println!("solve wall time: {:.3} ms", 1e3 * wall);
        walls.push(wall);
        last = Some(s);
    }
    let s = last.expect("at least one solve");
    let (uses_k, uses_c) = p.model.uses();
    let shown = |uses: bool, v: f64| {
        if uses {
            format!("{v}")
        } else {
            "-".to_string()
        }
    };
    println!(
        "{} k {} c {} alpha {} speed {} step {}: {:?} after {} iterations (solved by {:?}); \
         J {:.12e}, J_w {:.9e} J, J_f {:.9e} N/s^1.5, T_DS {:.6} s, peak vGRF {:.4} BW, {} peaks; \
         violation {:.1e}, stationarity {:.1e}",
        p.model.name(),
        shown(uses_k, s.params.k),
        shown(uses_c, s.params.c),
        p.alpha,
        p.speed,
        p.step_length,
        s.status,
        s.info.iterations,
        s.info.solved_by,
        s.j,
        s.j_w,
        s.j_f,
        s.t_ds,
        s.peak_vgrf,
        s.n_peaks,
        s.info.constraint_violation,
        s.info.stationarity
    );
    if let Some(path) = opt.get("out") {
        std::fs::write(path, s.to_json()).unwrap_or_else(|e| {
            eprintln!("{path}: {e}");
            std::process::exit(1)
        });
    }
    let walls_json: Vec<String> = walls.iter().map(|w| format!("{w:e}")).collect();
    println!(
        "RESULT {{\"model\": \"{}\", \"status\": \"{:?}\", \"iterations\": {}, \"j\": {:e}, \
         \"t_ds\": {:e}, \"peak_vgrf\": {:e}, \"n_peaks\": {}, \"wall_s\": [{}], \
         \"solve_time_s\": {:e}, \"hessian_s\": {:e}, \"solved_by\": \"{:?}\"}}",
        model_arg,
        s.status,
        s.info.iterations,
        s.j,
        s.t_ds,
        s.peak_vgrf,
        s.n_peaks,
        walls_json.join(", "),
        s.info.times.total,
        s.info.times.hessian,
        s.info.solved_by
    );
}
