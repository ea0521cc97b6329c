//! (work in progress)

#[cfg(test)]
mod tests {
    use super::super::advance::Mesher;
    use super::super::{dump, TetParams};
    use glam::DVec3;

    #[test]
    #[ignore = "experiment: dumps the pocket left after the restarts"]
    fn dump_pockets_after_restarts() {
        for name in ["cavity_ring_thin.bin", "cavity_slotbox_thin.bin"] {
            let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("tests/data")
                .join(name);
            let c = dump::read_cavity(&path).unwrap();
            let s = c.sizes.iter().copied().fold(0.0, f64::max);
            let size = move |_: DVec3| s;
            let params = TetParams {
                seal_rounds: 0,
                relaxed_rounds: 0,
                ..TetParams::default()
            };
            let t0 = std::time::Instant::now();
            let mut m = Mesher::new(&c.points, &c.boundary, &size, &params);
            let _ = m.run();
            let open: Vec<[u32; 3]> = m
                .front
                .alive_ids()
                .iter()
                .map(|&f| m.front.faces[f as usize].v)
                .collect();
            eprintln!(
                "{name}: {} open after {:.1} s",
                open.len(),
                t0.elapsed().as_secs_f64()
            );
            dump::write_cavity(
                &std::path::Path::new("/tmp/cdt").join(format!("pocket_{name}")),
                &m.pts,
                &open,
                &[],
                &size,
            )
            .unwrap();
        }
    }
}

#[cfg(test)]
mod exp {
    use super::super::advance::Mesher;
    use super::super::{dump, TetParams};
    use glam::DVec3;

    #[test]
    #[ignore = "experiment: the carve alone on the whole cavity"]
    fn carve_whole_cavity() {
        let _ = tracing_subscriber::fmt()
            .with_env_filter("hexdom=debug")
            .with_writer(std::io::stderr)
            .try_init();
        let names = std::env::var("CDT_NAMES").unwrap();
        for name in names.split(',') {
            let path = std::path::Path::new(name);
            let c = dump::read_cavity(path).unwrap();
            let s = c.sizes.iter().copied().fold(0.0, f64::max);
            let size = move |_: DVec3| s;
            let params = TetParams::default();
            let t0 = std::time::Instant::now();
            let mut m = Mesher::new(&c.points, &c.boundary, &size, &params);
            m.work_budget = usize::MAX;
            let all = m.front.alive_ids();
            let ok = m.carve_pocket(&all);
            eprintln!(
                "{name}: closed {ok}, {} open, {} tets, {} points added, {:.1} s",
                m.front.n_alive,
                m.tets.len(),
                m.pts.len() - c.points.len(),
                t0.elapsed().as_secs_f64()
            );
        }
    }
}
