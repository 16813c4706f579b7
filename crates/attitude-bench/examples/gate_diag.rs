//! Scratch diagnostic (not committed).
use attitude::filter::robust::{Robust, RobustParams};
use attitude::filter::{OrientationFilter, Status};
use attitude::metrics::attitude_errors;
use attitude_io::{InputOptions, RecordReader, SampleRows};
use std::path::Path;
fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let path = Path::new(&args[0]);
    let o = InputOptions::default();
    let (rows, _) = SampleRows::read_all(path, &o, false).unwrap();
    let mut gt = vec![];
    for r in RecordReader::open(path, &o).unwrap() {
        gt.push(r.unwrap().q);
    }
    let mut f = Robust::<f64>::new(RobustParams {
        acc_gate: true,
        ..Default::default()
    })
    .unwrap();
    let mut f0 = Robust::<f64>::new(RobustParams::default()).unwrap();
    for (i, r) in rows.iter().enumerate() {
        let st = f.update(&r.sample);
        f0.update(&r.sample);
        let Some(q) = gt[i] else { continue };
        let e = attitude_errors(&f.attitude(), &q)
            .inclination_rad
            .to_degrees();
        let e0 = attitude_errors(&f0.attitude(), &q)
            .inclination_rad
            .to_degrees();
        let s = f.state();
        println!(
            "{:.2} {:.3} {:.3} {} {:.2} {:.2} {:.2} {:.2}",
            r.t_s,
            e,
            e0,
            st.contains(Status::ACC_REJECTED) as u8,
            s.acc_dv_i.norm(),
            s.acc_dp_i.norm(),
            s.acc_path_m_s,
            s.acc_disagree_s
        );
    }
}
