//! The FIS file format: TOML, written to be read and edited by hand.
//!
//! ```toml
//! format = 1            # file format version (optional when reading; 1 is the only one)
//! name = "fuzzy-pid"
//!
//! [[input]]
//! name = "e"
//! range = [-3.0, 3.0]   # the universe [min, max]; inputs outside are clipped to it
//! terms = [
//!   { name = "NB", shape = "gaussian", params = [-3.0, 0.5] },        # mean, sigma
//!   { name = "Z", shape = "triangular", params = [-1.0, 0.0, 1.0] },  # a, b (peak), c
//!   { name = "PB", shape = "trapezoidal", params = [2.0, 3.0, 3.0, 3.0] }, # a, b, c, d
//! ]
//!
//! [[output]]             # output terms must be triangular or trapezoidal
//! name = "dKp"
//! range = [-3.0, 3.0]
//! terms = [ { name = "Z", shape = "triangular", params = [-1.0, 0.0, 1.0] } ]
//!
//! rules = [              # AND of the `if` part; variables left out are not tested
//!   { if = { e = "NB", ec = "NB" }, then = { dKp = "PB", dKi = "NB" }, weight = 1.0 },
//! ]
//! ```
//!
//! (In a real file `rules` must come before the first `[[input]]` table, as TOML puts
//! top-level keys first; [`to_toml`] writes it that way.) `weight` is optional
//! (default 1). Every error names the line, and the field, at fault.

use super::fis::{Fis, FisError, Rule, Term, Variable};
use super::membership::MembershipFn;
use serde::Deserialize;
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use toml::Spanned;

/// The file format version this code reads and writes.
pub const FORMAT_VERSION: u32 = 1;

/// Why a FIS file could not be read or written.
#[derive(Debug, thiserror::Error)]
pub enum FisFileError {
    /// The file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// Not valid TOML, or a field of the wrong type, missing or unknown (the message
    /// gives the line and column).
    #[error("{0}")]
    Syntax(String),
    /// A field has a value the FIS cannot use.
    #[error("{field} (line {line}): {message}")]
    Invalid {
        /// 1-based line number.
        line: usize,
        /// The field at fault, e.g. `input "e", term "NB", params`.
        field: String,
        /// What is wrong and what is expected.
        message: String,
    },
    /// The FIS as a whole is inconsistent.
    #[error("{0}")]
    Fis(#[from] FisError),
}

/// The document as read. Public so tools can inspect a file without building a FIS.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FisFile {
    /// Format version (default [`FORMAT_VERSION`]).
    pub format: Option<Spanned<u32>>,
    /// FIS name (default `"fis"`).
    pub name: Option<String>,
    /// Input variables.
    #[serde(default)]
    pub input: Vec<Spanned<VarSpec>>,
    /// Output variables.
    #[serde(default)]
    pub output: Vec<Spanned<VarSpec>>,
    /// Rules.
    #[serde(default)]
    pub rules: Vec<Spanned<RuleSpec>>,
}

/// A variable as written in the file.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VarSpec {
    /// Variable name.
    pub name: String,
    /// Universe `[min, max]`.
    pub range: Spanned<[f64; 2]>,
    /// Terms.
    pub terms: Vec<Spanned<TermSpec>>,
}

/// A term as written in the file.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TermSpec {
    /// Term name.
    pub name: String,
    /// `"gaussian"` (params mean, sigma), `"triangular"` (a, b, c) or `"trapezoidal"`
    /// (a, b, c, d).
    pub shape: Shape,
    /// The shape's parameters.
    pub params: Vec<f64>,
}

/// Membership function shape names.
#[derive(Clone, Copy, Debug, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Shape {
    /// Gaussian: mean, sigma.
    Gaussian,
    /// Triangle: a, b, c.
    Triangular,
    /// Trapezoid: a, b, c, d.
    Trapezoidal,
}

/// A rule as written in the file.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RuleSpec {
    /// Input variable name -> term name.
    #[serde(rename = "if")]
    pub when: BTreeMap<String, String>,
    /// Output variable name -> term name.
    pub then: BTreeMap<String, String>,
    /// Weight in `[0, 1]` (default 1).
    pub weight: Option<f64>,
}

/// The 1-based line of `text` that byte `offset` is on.
fn line_of(text: &str, offset: usize) -> usize {
    text.as_bytes()[..offset.min(text.len())]
        .iter()
        .filter(|&&b| b == b'\n')
        .count()
        + 1
}

/// Parses a FIS from TOML text.
pub fn parse_fis(text: &str) -> Result<Fis, FisFileError> {
    let doc: FisFile = toml::from_str(text).map_err(|e| FisFileError::Syntax(e.to_string()))?;
    check_format(text, &doc)?;
    let inputs = read_variables(text, "input", &doc.input, false)?;
    let outputs = read_variables(text, "output", &doc.output, true)?;
    if doc.rules.is_empty() {
        return Err(FisFileError::Fis(FisError::NoRules));
    }
    let rules = doc
        .rules
        .iter()
        .enumerate()
        .map(|(r, spec)| read_rule(text, r, spec, &inputs, &outputs))
        .collect::<Result<Vec<_>, _>>()?;
    Ok(Fis::new(
        doc.name.unwrap_or_else(|| "fis".into()),
        inputs,
        outputs,
        rules,
    )?)
}

/// The error for the field `field` of the value at `span` of `text`: its line and what is
/// wrong.
fn invalid(
    text: &str,
    span: std::ops::Range<usize>,
    field: String,
    message: String,
) -> FisFileError {
    FisFileError::Invalid {
        line: line_of(text, span.start),
        field,
        message,
    }
}

/// Refuses a file whose `format` is given and is not [`FORMAT_VERSION`].
fn check_format(text: &str, doc: &FisFile) -> Result<(), FisFileError> {
    if let Some(f) = &doc.format {
        if *f.get_ref() != FORMAT_VERSION {
            return Err(invalid(
                text,
                f.span(),
                "format".into(),
                format!(
                    "unsupported version {}, this build reads {FORMAT_VERSION}",
                    f.get_ref()
                ),
            ));
        }
    }
    Ok(())
}

/// The `[[input]]` or `[[output]]` variables (`kind` names which) as read, in order; at
/// least one is needed, and an output's terms must be piecewise linear.
fn read_variables(
    text: &str,
    kind: &str,
    specs: &[Spanned<VarSpec>],
    output: bool,
) -> Result<Vec<Variable>, FisFileError> {
    if specs.is_empty() {
        return Err(FisFileError::Syntax(format!(
            "no [[{kind}]] table: a FIS needs at least one {kind} variable"
        )));
    }
    specs
        .iter()
        .map(|v| read_variable(text, kind, v.get_ref(), output))
        .collect()
}

/// One variable: its universe checked, its terms read (names unique, shapes valid).
fn read_variable(
    text: &str,
    kind: &str,
    vs: &VarSpec,
    output: bool,
) -> Result<Variable, FisFileError> {
    let [min, max] = *vs.range.get_ref();
    if !(min.is_finite() && max.is_finite() && min < max) {
        return Err(invalid(
            text,
            vs.range.span(),
            format!("{kind} \"{}\", range", vs.name),
            format!("must be [min, max] with min < max, got [{min}, {max}]"),
        ));
    }
    let mut terms: Vec<Term> = Vec::new();
    for t in &vs.terms {
        let ts = t.get_ref();
        if terms.iter().any(|u| u.name == ts.name) {
            return Err(invalid(
                text,
                t.span(),
                format!("{kind} \"{}\", term \"{}\"", vs.name, ts.name),
                "a second term of this name: every term of a variable needs its own name (rules refer to terms by name)".into(),
            ));
        }
        let mf = read_membership(text, kind, vs, t, output)?;
        terms.push(Term {
            name: ts.name.clone(),
            mf,
        });
    }
    Ok(Variable {
        name: vs.name.clone(),
        min,
        max,
        terms,
    })
}

/// The membership function of term `t` of variable `vs`: its shape with the right number
/// of parameters, valid, and piecewise linear if the variable is an `output`.
fn read_membership(
    text: &str,
    kind: &str,
    vs: &VarSpec,
    t: &Spanned<TermSpec>,
    output: bool,
) -> Result<MembershipFn, FisFileError> {
    let ts = t.get_ref();
    let field = format!("{kind} \"{}\", term \"{}\", params", vs.name, ts.name);
    let p = &ts.params;
    let mf = match (ts.shape, p.len()) {
        (Shape::Gaussian, 2) => MembershipFn::Gaussian {
            mean: p[0],
            sigma: p[1],
        },
        (Shape::Triangular, 3) => MembershipFn::Triangular {
            a: p[0],
            b: p[1],
            c: p[2],
        },
        (Shape::Trapezoidal, 4) => MembershipFn::Trapezoidal {
            a: p[0],
            b: p[1],
            c: p[2],
            d: p[3],
        },
        (shape, n) => {
            let want = match shape {
                Shape::Gaussian => "2 (mean, sigma)",
                Shape::Triangular => "3 (a, b, c)",
                Shape::Trapezoidal => "4 (a, b, c, d)",
            };
            return Err(invalid(
                text,
                t.span(),
                field,
                format!("expected {want}, got {n}"),
            ));
        }
    };
    if let Err(e) = mf.validate() {
        return Err(invalid(text, t.span(), field, e.to_string()));
    }
    if output && !mf.is_piecewise_linear() {
        return Err(invalid(
            text,
            t.span(),
            format!("{kind} \"{}\", term \"{}\", shape", vs.name, ts.name),
            "output terms must be triangular or trapezoidal".into(),
        ));
    }
    Ok(mf)
}

/// Rule `r` (0-based) of the file: its `if` and `then` entries resolved to term indices,
/// its weight in `[0, 1]`, at least one entry on each side.
fn read_rule(
    text: &str,
    r: usize,
    spec: &Spanned<RuleSpec>,
    inputs: &[Variable],
    outputs: &[Variable],
) -> Result<Rule, FisFileError> {
    let rs = spec.get_ref();
    let antecedents = resolve_terms(text, r, spec, &rs.when, inputs, "if")?;
    let consequents = resolve_terms(text, r, spec, &rs.then, outputs, "then")?;
    let weight = rs.weight.unwrap_or(1.0);
    if !(0.0..=1.0).contains(&weight) {
        return Err(invalid(
            text,
            spec.span(),
            format!("rule {}, weight", r + 1),
            format!("must be in [0, 1], got {weight}"),
        ));
    }
    if antecedents.iter().all(Option::is_none) || consequents.iter().all(Option::is_none) {
        return Err(invalid(
            text,
            spec.span(),
            format!("rule {}", r + 1),
            "needs at least one `if` and one `then` entry".into(),
        ));
    }
    Ok(Rule {
        antecedents,
        consequents,
        weight,
    })
}

/// The term index per variable of `vars` named by the `part` (`if` or `then`) map of rule
/// `r`, `None` for a variable it leaves out; an unknown variable or term is an error.
fn resolve_terms(
    text: &str,
    r: usize,
    spec: &Spanned<RuleSpec>,
    map: &BTreeMap<String, String>,
    vars: &[Variable],
    part: &str,
) -> Result<Vec<Option<usize>>, FisFileError> {
    let mut idx = vec![None; vars.len()];
    for (vname, tname) in map {
        let Some(vi) = vars.iter().position(|v| &v.name == vname) else {
            let known: Vec<&str> = vars.iter().map(|v| v.name.as_str()).collect();
            return Err(invalid(
                text,
                spec.span(),
                format!("rule {}, {part}", r + 1),
                format!("no variable `{vname}` here; expected one of {known:?}"),
            ));
        };
        let Some(ti) = vars[vi].term_index(tname) else {
            let known: Vec<&str> = vars[vi].terms.iter().map(|t| t.name.as_str()).collect();
            return Err(invalid(
                text,
                spec.span(),
                format!("rule {}, {part}.{vname}", r + 1),
                format!("no term `{tname}`; expected one of {known:?}"),
            ));
        };
        idx[vi] = Some(ti);
    }
    Ok(idx)
}

/// A TOML string literal.
fn q(s: &str) -> String {
    toml::Value::String(s.to_string()).to_string()
}

/// A TOML key: bare if it can be, quoted otherwise.
fn key(s: &str) -> String {
    let bare = !s.is_empty()
        && s.chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-');
    if bare {
        s.to_string()
    } else {
        q(s)
    }
}

/// Writes a FIS as TOML text (the format [`parse_fis`] reads; floats round-trip exactly).
pub fn to_toml(fis: &Fis) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "# Mamdani FIS: AND = min, implication = min * weight, aggregation = max,"
    );
    let _ = writeln!(
        s,
        "# centroid defuzzification; inputs are clipped to their range."
    );
    let _ = writeln!(s, "format = {FORMAT_VERSION}");
    let _ = writeln!(s, "name = {}", q(fis.name()));
    let _ = writeln!(s, "\nrules = [");
    for r in fis.rules() {
        let part = |vars: &[Variable], idx: &[Option<usize>]| {
            let items: Vec<String> = vars
                .iter()
                .zip(idx)
                .filter_map(|(v, i)| {
                    i.map(|i| format!("{} = {}", key(&v.name), q(&v.terms[i].name)))
                })
                .collect();
            items.join(", ")
        };
        let _ = writeln!(
            s,
            "  {{ if = {{ {} }}, then = {{ {} }}, weight = {:?} }},",
            part(fis.inputs(), &r.antecedents),
            part(fis.outputs(), &r.consequents),
            r.weight
        );
    }
    let _ = writeln!(s, "]");
    for (kind, vars) in [("input", fis.inputs()), ("output", fis.outputs())] {
        for v in vars {
            let _ = writeln!(
                s,
                "\n[[{kind}]]\nname = {}\nrange = [{:?}, {:?}]\nterms = [",
                q(&v.name),
                v.min,
                v.max
            );
            for t in &v.terms {
                let (shape, params): (&str, Vec<f64>) = match t.mf {
                    MembershipFn::Gaussian { mean, sigma } => ("gaussian", vec![mean, sigma]),
                    MembershipFn::Triangular { a, b, c } => ("triangular", vec![a, b, c]),
                    MembershipFn::Trapezoidal { a, b, c, d } => ("trapezoidal", vec![a, b, c, d]),
                };
                let ps: Vec<String> = params.iter().map(|p| format!("{p:?}")).collect();
                let _ = writeln!(
                    s,
                    "  {{ name = {}, shape = \"{shape}\", params = [{}] }},",
                    q(&t.name),
                    ps.join(", ")
                );
            }
            let _ = writeln!(s, "]");
        }
    }
    s
}

/// Reads a FIS file.
pub fn load_fis(path: &Path) -> Result<Fis, FisFileError> {
    let text = cosim_model::files::read_text(
        path,
        cosim_model::files::MAX_TEXT_BYTES,
        "a FIS file",
        "give a FIS file (`cosim fuzzy export` writes one)",
    )
    .map_err(|source| FisFileError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    parse_fis(&text).map_err(|e| match e {
        FisFileError::Invalid {
            line,
            field,
            message,
        } => FisFileError::Invalid {
            line,
            field: format!("{}: {field}", path.display()),
            message,
        },
        FisFileError::Syntax(m) => FisFileError::Syntax(format!("{}: {m}", path.display())),
        FisFileError::Fis(e) => FisFileError::Syntax(format!("{}: {e}", path.display())),
        other => other,
    })
}

/// Writes a FIS file.
pub fn save_fis(fis: &Fis, path: &Path) -> Result<(), FisFileError> {
    std::fs::write(path, to_toml(fis)).map_err(|source| FisFileError::Io {
        path: path.to_path_buf(),
        source,
    })
}
