//! Generated decks (the paper's format) used by the benchmarks, the tests and `msqs bench
//! --decks`: a chain of N segments, whose exact answer is one elastic catenary, and a 12-line
//! spread with clump weights and buoys.

/// A paper-format chain of `n` steel segments (Fig. 5's line type) of 500/n m each, from an
/// anchor Fix node at (325, 0, -350) to a fairlead Fix node at the origin, through n - 1
/// Connect nodes whose `#` guesses lie on the straight chord. The line is fully suspended, so
/// the chain is exactly one elastic catenary of 500 m (the Connect nodes carry nothing).
pub fn chain_deck(n: usize) -> String {
    let (anchor, fairlead) = ([325.0, 0.0, -350.0], [0.0, 0.0, 0.0]);
    let mut nodes = format!(
        "1 fix {} {} {} 0 0 # # #\n",
        anchor[0], anchor[1], anchor[2]
    );
    for k in 1..n {
        let t = k as f64 / n as f64;
        let p: Vec<f64> = (0..3)
            .map(|i| anchor[i] + t * (fairlead[i] - anchor[i]))
            .collect();
        nodes.push_str(&format!(
            "{} connect #{} #{} #{} 0 0 0 0 0\n",
            k + 1,
            p[0],
            p[1],
            p[2]
        ));
    }
    nodes.push_str(&format!(
        "{} fix {} {} {} 0 0 # # #\n",
        n + 1,
        fairlead[0],
        fairlead[1],
        fairlead[2]
    ));
    let mut lines = String::new();
    for k in 1..=n {
        lines.push_str(&format!(
            "{k} steel {} {k} {} plot\n",
            500.0 / n as f64,
            k + 1
        ));
    }
    paper_deck("steel 0.25 7000 200E9 1.0\n", &nodes, &lines)
}

/// A paper-format deck from its three tables' rows.
pub fn paper_deck(dictionary: &str, nodes: &str, lines: &str) -> String {
    format!(
        "----- LINE DICTIONARY -----\n\
         LineType Diam RhoInAir E CB\n\
         (-) (m) (kg/m^3) (N/m^2) (-)\n\
         {dictionary}\
         ----- NODE PROPERTIES -----\n\
         Node Type X Y Z M B FX FY FZ\n\
         (-) (-) (m) (m) (m) (kg) (m^3) (N) (N) (N)\n\
         {nodes}\
         ----- LINE PROPERTIES -----\n\
         Element LineType UnstrLen NodeAnch NodeFair Flags\n\
         (-) (-) (m) (-) (-) (-)\n\
         {lines}"
    )
}

/// A 12-line spread in 200 m of water (paper format): lines every 30 degrees from anchors at a
/// 600 m radius to vessel fairleads at a 20 m radius, 10 m below the surface. Each line is
/// chain (anchor to a 3 t clump weight, 300 m), wire (clump to a 15 m^3 buoy, 200 m) and
/// polyester (buoy to fairlead, 150 m): 24 Connect nodes, 72 outer unknowns.
pub fn spread12_deck() -> String {
    let (depth, anchor_r, fair_r, draft) = (200.0, 600.0, 20.0, 10.0);
    let mut nodes = String::new();
    let mut lines = String::new();
    for k in 0..12 {
        let a = (k as f64 * 30.0).to_radians();
        let (c, s) = (a.cos(), a.sin());
        let id = 4 * k + 1;
        let at = |r: f64| (r * c, r * s);
        let (ax, ay) = at(anchor_r);
        let (cx, cy) = at(330.0);
        let (bx, by) = at(170.0);
        let (fx, fy) = at(fair_r);
        nodes.push_str(&format!("{id} fix {ax} {ay} -{depth} 0 0 # # #\n"));
        nodes.push_str(&format!(
            "{} connect #{cx} #{cy} #-150 3000 0 0 0 0\n",
            id + 1
        ));
        nodes.push_str(&format!("{} connect #{bx} #{by} #-60 0 15 0 0 0\n", id + 2));
        nodes.push_str(&format!("{} vessel {fx} {fy} -{draft} 0 0 # # #\n", id + 3));
        let e = 3 * k + 1;
        lines.push_str(&format!("{e} chain 300 {id} {} plot\n", id + 1));
        lines.push_str(&format!("{} wire 200 {} {} plot\n", e + 1, id + 1, id + 2));
        lines.push_str(&format!("{} poly 150 {} {} plot\n", e + 2, id + 2, id + 3));
    }
    paper_deck(
        "chain 0.12 7800 80E9 1.0\nwire 0.08 7800 60E9 0.5\npoly 0.15 1350 5E9 0.5\n",
        &nodes,
        &lines,
    )
}
