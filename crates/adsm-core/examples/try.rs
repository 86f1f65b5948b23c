use adsm_core::guess::default_guess;
use adsm_core::sqp::{Settings, Sqp};
use adsm_core::transcription::Transcription;
use adsm_core::Params;
fn main() {
    let a: Vec<f64> = std::env::args().skip(1).map(|s| s.parse().unwrap()).collect();
    let p = Params::builder().speed(a[0]).k(a[1]).c(a[2]).alpha(a[3]).build().unwrap();
    let tr = Transcription::new(&p);
    let x0 = tr.scale(&default_guess(&tr));
    let st = Settings::builder().verbose(true).max_iter(200).build().unwrap();
    let out = Sqp::new(&tr, &st).run(x0, None);
    let (f, jw, jf) = tr.objective(&out.xs);
    let x = tr.unscale(&out.xs);
    println!("{:?} iters {} qp_it {} f {f} jw {jw} jf {jf} tds {} time {:.3}s", out.status, out.info.iterations, out.info.qp_iterations, x[tr.layout.tds], out.info.times.total);
    println!("{:?}", out.info.times);
}
