//! The paper's own numbers replayed through a campaign: an in-process "simulator" answers each
//! screening run with the response of paper Table 3 and each Box-Behnken run with Table 5
//! (the designs come out in the paper's run order), and every verification run with the
//! paper's simulated 3.29164 kg (§3.1.4). The campaign must then report Table 4's
//! significant factors and p-values, Eq. (6), Table 6's model p-value, and the relative error
//! 1.84 % of the paper.

use std::path::{Path, PathBuf};
use tilth_campaign::{AdvanceOptions, Campaign, InProcessExecutor, Outcome};

mod common;
use common::{factor_tables, tmp, PAPER_FACTORS};

/// Paper Table 3, soil adhesion mass Q (kg), runs 1–12.
const TABLE3: [f64; 12] = [
    3.08929, 3.16071, 2.57697, 4.26519, 1.89305, 4.80082, 3.28965, 3.44142, 3.81288, 3.45382,
    2.30370, 3.82330,
];
/// Paper Table 5, Q (kg), runs 1–17.
const TABLE5: [f64; 17] = [
    4.18287, 3.83967, 4.22254, 3.56838, 3.17658, 2.59036, 4.34951, 3.50291, 3.44985, 2.80660,
    4.49234, 3.90811, 3.16467, 3.20683, 3.35562, 3.35264, 3.21725,
];

fn replay(dir: &Path) -> Result<(), String> {
    let name = dir.file_name().unwrap().to_string_lossy().into_owned();
    let (stage, idx) = name.rsplit_once('-').unwrap();
    let i: usize = idx.parse::<usize>().unwrap() - 1;
    let y = match stage {
        "screening" => TABLE3[i],
        "rsm" => TABLE5[i],
        "verify" => 3.29164,
        _ => return Err(format!("unexpected run {name}")),
    };
    let s = format!("{{\"finished\": true, \"responses\": {{\"adhered_mass_kg\": {y}}}}}");
    std::fs::write(dir.join("summary.json"), s).map_err(|e| e.to_string())
}

#[test]
fn the_papers_tables_replayed_give_the_papers_conclusions() {
    let d = tmp("replay");
    std::fs::copy(
        concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/base.toml"),
        d.join("base.toml"),
    )
    .unwrap();
    let mut text = String::from(
        "name = \"paper\"\nbase_scenario = \"base.toml\"\ntarget = 3.23205\ncandidates = 2\ntolerance = 0.05\n",
    );
    text += &factor_tables(&PAPER_FACTORS);
    std::fs::write(d.join("campaign.toml"), text).unwrap();
    let c = Campaign::create(&d.join("campaign.toml"), &d.join("c")).unwrap();
    let mut ex = InProcessExecutor { run: replay };
    let r = match c
        .advance(Some(&mut ex), &AdvanceOptions::default())
        .unwrap()
    {
        Outcome::Finished(r) => r,
        o => panic!("{o:?}"),
    };
    // Table 4: C, E, G significant at 0.05, in that order of significance.
    assert_eq!(r.screening.significant, ["C", "E", "G"]);
    let p = |n: &str| {
        r.screening
            .terms
            .iter()
            .find(|t| t.name == n)
            .unwrap()
            .p_value
            .unwrap()
    };
    for (n, table4) in [
        ("A", 0.0592),
        ("B", 0.0797),
        ("C", 0.0109),
        ("D", 0.3516),
        ("E", 0.0276),
        ("F", 0.1334),
        ("G", 0.0277),
        ("H", 0.1228),
    ] {
        assert!(
            (p(n) - table4).abs() < 5e-5,
            "p({n}) = {} vs Table 4 {table4}",
            p(n)
        );
    }
    assert!((r.screening.stats.r_squared - 0.9678).abs() < 5e-5);
    // Eq. (6), to the printed digits.
    let rsm = &r.rounds[0];
    assert!((rsm.intercept - 3.26).abs() < 0.005);
    for (n, eq6, digits) in [
        ("C", -0.3, 0.05),
        ("E", -0.18, 0.005),
        ("G", 0.53, 0.005),
        ("C:E", -0.078, 0.0005),
        ("C:G", -0.065, 0.0005),
        ("E:G", 0.015, 0.0005),
        ("C^2", 0.22, 0.005),
        ("E^2", 0.48, 0.005),
        ("G^2", -0.072, 0.0005),
    ] {
        let b = rsm.terms.iter().find(|t| t.name == n).unwrap().coefficient;
        assert!((b - eq6).abs() <= digits, "{n}: {b} vs Eq. (6) {eq6}");
    }
    // Table 6: model p = 0.0004, R² = 0.9616, lack of fit p = 0.0541.
    assert!((rsm.stats.model_p_value.unwrap() - 0.0004).abs() < 5e-5);
    assert!((rsm.stats.r_squared - 0.9616).abs() < 5e-5);
    assert!((rsm.stats.lack_of_fit_p_value.unwrap() - 0.0541).abs() < 5e-5);
    // The verified 3.29164 kg against 3.23205 kg: 1.84 %.
    let ch = r.chosen.as_ref().unwrap();
    assert!(
        (100.0 * ch.relative_error - 1.84).abs() < 0.005,
        "{}",
        ch.relative_error
    );
    assert!(r.within_tolerance);
    // Held factors at their middle level (Table 2), the solution inside the ranges.
    let v = |n: &str| ch.parameters.iter().find(|p| p.name == n).unwrap().value;
    assert_eq!(
        (v("A"), v("B"), v("D"), v("F"), v("H")),
        (0.45, 0.505, 0.375, 0.25, 5e5)
    );
    assert!(
        (0.01..=0.41).contains(&v("C"))
            && (0.1..=1.1).contains(&v("E"))
            && (50.0..=100.0).contains(&v("G"))
    );
    let _: PathBuf = c.dir.join("report.html");
    assert!(c.dir.join("report.html").exists());
}
