//! A fuzzy-PID design as text, in the paper's layouts: scale factors, base gains, the
//! membership placement of Table 6 and the rules of Tables 7-9 (what `cosim fuzzy export`
//! prints and the report shows per point).

use super::FuzzyPidDesign;
use crate::fuzzy::{SevenTermFis, TERM_NAMES};

/// The design as text: scale factors, base gains, Table 6 placement, Tables 7-9 rules.
pub fn design_report(d: &FuzzyPidDesign) -> String {
    let mut s = String::new();
    s += "Scale factors (joint: ke kec kup kui kud)\n";
    for (j, sc) in d.scales.iter().enumerate() {
        s += &format!(
            "  {j}: {:.4} {:.4} {:.4} {:.4} {:.4}\n",
            sc.ke, sc.kec, sc.kup, sc.kui, sc.kud
        );
    }
    s += "Base gains (joint: Kp0 Ki0 Kd0)\n";
    for (j, g) in d.base.iter().enumerate() {
        s += &format!("  {j}: {:.4} {:.4} {:.4}\n", g.kp, g.ki, g.kd);
    }
    s += &placement_table(&d.fis);
    s += &rule_table(&d.fis);
    s
}

fn placement_table(f: &SevenTermFis) -> String {
    let mut s = String::from(
        "Membership functions (Table 6 layout)\n  variable  domain      X1      X2      X3\n",
    );
    let names = ["e", "ec", "dKp", "dKi", "dKd"];
    for (name, p) in names.iter().zip(f.inputs.iter().chain(&f.outputs)) {
        s += &format!(
            "  {name:<8} {:>7.3} {:>7.3} {:>7.3} {:>7.3}\n",
            p.domain, p.x[0], p.x[1], p.x[2]
        );
    }
    s
}

/// Tables 7-9 layout: rows ec, columns e, cells dKp/dKi/dKd (and the weights the same way).
fn rule_table(f: &SevenTermFis) -> String {
    let mut s = term_grid(
        "Rules dKp/dKi/dKd (Tables 7-9 layout: rows ec, columns e)",
        |i, j| {
            let c = f.table[i][j];
            format!(
                "{}/{}/{}",
                TERM_NAMES[c[0] as usize], TERM_NAMES[c[1] as usize], TERM_NAMES[c[2] as usize]
            )
        },
    );
    s += &term_grid("Rule weights (rows ec, columns e)", |i, j| {
        format!("{:.4}", f.weights[i][j])
    });
    s
}

/// A grid over the seven terms under `title`: a header row of the e terms, then a row per
/// ec term `j`, each cell `cell(i, j)` for the e term `i`, in columns of 10 characters.
fn term_grid(title: &str, cell: impl Fn(usize, usize) -> String) -> String {
    let mut s = format!("{title}\n  ec\\e  ");
    for t in TERM_NAMES {
        s += &format!("{t:<10}");
    }
    s += "\n";
    for (j, ec) in TERM_NAMES.iter().enumerate() {
        s += &format!("  {ec:<6}");
        for i in 0..TERM_NAMES.len() {
            s += &format!("{:<10}", cell(i, j));
        }
        s += "\n";
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rule_table_is_transposed_like_tables_7_to_9() {
        let t = rule_table(&SevenTermFis::default());
        // Table 2 row e = NB, column ec = PB is Z/Z/PB: in Tables 7-9 layout it is row ec = PB, column e = NB.
        let row = t
            .lines()
            .find(|l| l.trim_start().starts_with("PB "))
            .expect("row PB");
        assert!(row.split_whitespace().nth(1) == Some("Z/Z/PB"), "{row}");
    }
}
