//! `adsm solve --sensitivities`: the JSON holds the five parameters' derivatives and
//! stdout summarizes them; without the flag the JSON has none.

use std::process::Command;

#[test]
fn solve_with_sensitivities_writes_and_prints_them() {
    // removed when dropped, also when the test fails
    let tmp = tempfile::Builder::new()
        .prefix("adsm-sens-cli-")
        .tempdir()
        .unwrap();
    let dir = tmp.path();
    let run = |flag: Option<&str>, name: &str| {
        let out = dir.join(name);
        let mut args = vec![
            "solve", "--k", "5e4", "--c", "100", "--alpha", "5e-4", "--n-ds", "10", "--n-ss", "20",
            "--out",
        ];
        let o = out.to_str().unwrap().to_string();
        args.push(&o);
        args.extend(flag);
        let r = Command::new(env!("CARGO_BIN_EXE_adsm"))
            .args(&args)
            .output()
            .expect("run adsm");
        assert_eq!(
            r.status.code(),
            Some(0),
            "{}",
            String::from_utf8_lossy(&r.stderr)
        );
        let json: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
        (String::from_utf8_lossy(&r.stdout).to_string(), json)
    };
    let (stdout, json) = run(Some("--sensitivities"), "with.json");
    let sens = &json["sensitivities"];
    assert_eq!(sens["status"], "ok", "{sens}");
    let params = sens["params"].as_array().unwrap();
    let names: Vec<&str> = params
        .iter()
        .map(|p| p["param"].as_str().unwrap())
        .collect();
    assert_eq!(names, ["k", "c", "alpha", "speed", "step_length"]);
    for p in params {
        assert_eq!(p["dvgrf_101"].as_array().unwrap().len(), 101);
        assert!(p["dj"].as_f64().unwrap().is_finite());
    }
    assert!(stdout.contains("sensitivity  ok"), "{stdout}");
    assert!(stdout.contains("d/dstep_length"), "{stdout}");
    let (stdout, json) = run(None, "without.json");
    assert!(json.get("sensitivities").is_none());
    assert!(!stdout.contains("sensitivity"));
}
