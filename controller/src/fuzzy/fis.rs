//! The description of a Mamdani fuzzy inference system: variables, terms and rules.
//!
//! A [`Fis`] is immutable, validated data. [`Fis::compile`] turns it into the flat,
//! allocation-free [`CompiledFis`] engine that evaluates it.
//!
//! Semantics (Mamdani): AND = min over a rule's antecedents, implication = min of the
//! output term with the rule's firing strength times its weight, aggregation = max over
//! rules, defuzzification = centroid of the aggregate over the output universe. Inputs
//! outside their universe are clipped to it. An output no rule fires takes its
//! universe's midpoint.

use super::inference::CompiledFis;
use super::membership::{MembershipError, MembershipFn};
use serde::{Deserialize, Serialize};

/// Most terms a variable may have (keeps the engine's scratch on the stack).
pub const MAX_TERMS: usize = 16;
/// Most input variables.
pub const MAX_INPUTS: usize = 8;
/// Most output variables.
pub const MAX_OUTPUTS: usize = 8;

/// A linguistic term: a name and its membership function.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Term {
    /// Name, e.g. `"NB"`; unique within its variable.
    pub name: String,
    /// Membership function over the variable's universe.
    pub mf: MembershipFn,
}

/// A linguistic variable: a name, a universe `[min, max]` and its terms.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Variable {
    /// Name, e.g. `"e"`; unique within the FIS.
    pub name: String,
    /// Lower end of the universe of discourse.
    pub min: f64,
    /// Upper end of the universe of discourse (`> min`).
    pub max: f64,
    /// The terms, at least one, at most [`MAX_TERMS`].
    pub terms: Vec<Term>,
}

impl Variable {
    /// The index of the term called `name`.
    pub fn term_index(&self, name: &str) -> Option<usize> {
        self.terms.iter().position(|t| t.name == name)
    }

    /// The universe's midpoint, the neutral value of an output no rule fires.
    pub fn midpoint(&self) -> f64 {
        0.5 * (self.min + self.max)
    }
}

/// A rule: `IF in_0 is A_0 AND in_1 is A_1 ... THEN out_0 is C_0, ...` with a weight.
///
/// `None` in `antecedents` means "any value" (the input is not tested); `None` in
/// `consequents` means the rule says nothing about that output.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Rule {
    /// Per input variable, the index of the tested term, or `None`.
    pub antecedents: Vec<Option<usize>>,
    /// Per output variable, the index of the concluded term, or `None`.
    pub consequents: Vec<Option<usize>>,
    /// Rule weight in `[0, 1]`: the firing strength is multiplied by it.
    pub weight: f64,
}

/// Why a FIS description is invalid. Each variant names the offending item.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum FisError {
    /// No input or no output variables, or more than the engine supports.
    #[error("a FIS needs 1..={MAX_INPUTS} inputs and 1..={MAX_OUTPUTS} outputs, got {inputs} inputs and {outputs} outputs")]
    VariableCount {
        /// Inputs given.
        inputs: usize,
        /// Outputs given.
        outputs: usize,
    },
    /// A variable's universe is empty, reversed or not finite.
    #[error("variable `{variable}`: universe [{min}, {max}] must be finite with min < max")]
    BadUniverse {
        /// Variable name.
        variable: String,
        /// Given lower end.
        min: f64,
        /// Given upper end.
        max: f64,
    },
    /// A variable has no terms or too many.
    #[error("variable `{variable}`: needs 1..={MAX_TERMS} terms, got {count}")]
    TermCount {
        /// Variable name.
        variable: String,
        /// Terms given.
        count: usize,
    },
    /// Two variables, or two terms of one variable, share a name.
    #[error("duplicate name `{name}`")]
    DuplicateName {
        /// The repeated name.
        name: String,
    },
    /// A term's membership function is invalid.
    #[error("variable `{variable}`, term `{term}`: {source}")]
    BadTerm {
        /// Variable name.
        variable: String,
        /// Term name.
        term: String,
        /// What is wrong with it.
        source: MembershipError,
    },
    /// An output term is Gaussian: the exact centroid needs piecewise-linear outputs.
    #[error("output `{variable}`, term `{term}`: output terms must be triangular or trapezoidal (the centroid is computed exactly for piecewise-linear shapes)")]
    GaussianOutput {
        /// Variable name.
        variable: String,
        /// Term name.
        term: String,
    },
    /// A rule has the wrong number of antecedents or consequents.
    #[error("rule {rule}: expected {expected} {what}, got {got}")]
    RuleArity {
        /// Rule index (0-based).
        rule: usize,
        /// `"antecedents"` or `"consequents"`.
        what: &'static str,
        /// The number of input (output) variables.
        expected: usize,
        /// The number given.
        got: usize,
    },
    /// A rule refers to a term index the variable does not have.
    #[error("rule {rule}: variable `{variable}` has no term number {index}")]
    RuleTerm {
        /// Rule index (0-based).
        rule: usize,
        /// Variable name.
        variable: String,
        /// The bad term index.
        index: usize,
    },
    /// A rule tests no input or concludes no output.
    #[error("rule {rule}: needs at least one antecedent and one consequent")]
    EmptyRule {
        /// Rule index (0-based).
        rule: usize,
    },
    /// No rule at all: every output would sit at its universe's midpoint whatever the
    /// inputs.
    #[error("the FIS has no rules, so every output would be constant (its universe's midpoint); add rules (`rules = [{{ if = {{ e = \"NB\" }}, then = {{ dKp = \"PB\" }} }}]`)")]
    NoRules,
    /// A rule weight outside `[0, 1]`.
    #[error("rule {rule}: weight must be in [0, 1], got {weight}")]
    RuleWeight {
        /// Rule index (0-based).
        rule: usize,
        /// The bad weight.
        weight: f64,
    },
}

/// A validated Mamdani FIS. Build with [`Fis::new`]; evaluate with [`Fis::compile`].
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Fis {
    name: String,
    inputs: Vec<Variable>,
    outputs: Vec<Variable>,
    rules: Vec<Rule>,
}

impl Fis {
    /// Validates and builds a FIS.
    pub fn new(
        name: impl Into<String>,
        inputs: Vec<Variable>,
        outputs: Vec<Variable>,
        rules: Vec<Rule>,
    ) -> Result<Self, FisError> {
        check_variable_count(&inputs, &outputs)?;
        check_variables(&inputs, &outputs)?;
        if rules.is_empty() {
            return Err(FisError::NoRules);
        }
        for (r, rule) in rules.iter().enumerate() {
            check_rule(r, rule, &inputs, &outputs)?;
        }
        Ok(Fis {
            name: name.into(),
            inputs,
            outputs,
            rules,
        })
    }

    /// The FIS name.
    pub fn name(&self) -> &str {
        &self.name
    }
    /// The input variables, in order.
    pub fn inputs(&self) -> &[Variable] {
        &self.inputs
    }
    /// The output variables, in order.
    pub fn outputs(&self) -> &[Variable] {
        &self.outputs
    }
    /// The rules, in order.
    pub fn rules(&self) -> &[Rule] {
        &self.rules
    }

    /// Compiles the FIS into the fast inference engine.
    pub fn compile(&self) -> CompiledFis {
        CompiledFis::new(self)
    }
}

/// Refuses no inputs or no outputs, or more than the engine supports.
fn check_variable_count(inputs: &[Variable], outputs: &[Variable]) -> Result<(), FisError> {
    if inputs.is_empty()
        || outputs.is_empty()
        || inputs.len() > MAX_INPUTS
        || outputs.len() > MAX_OUTPUTS
    {
        return Err(FisError::VariableCount {
            inputs: inputs.len(),
            outputs: outputs.len(),
        });
    }
    Ok(())
}

/// Checks the inputs, then the outputs, in order: every variable's name unique in the
/// FIS, then the variable itself ([`check_variable`]).
fn check_variables(inputs: &[Variable], outputs: &[Variable]) -> Result<(), FisError> {
    let mut names: Vec<&str> = Vec::new();
    for (is_output, v) in inputs
        .iter()
        .map(|v| (false, v))
        .chain(outputs.iter().map(|v| (true, v)))
    {
        if names.contains(&v.name.as_str()) {
            return Err(FisError::DuplicateName {
                name: v.name.clone(),
            });
        }
        names.push(&v.name);
        check_variable(v, is_output)?;
    }
    Ok(())
}

/// One variable: a finite universe with `min < max`, 1 to [`MAX_TERMS`] terms of unique
/// names, each membership function valid and, for an output, piecewise linear.
fn check_variable(v: &Variable, is_output: bool) -> Result<(), FisError> {
    if !(v.min.is_finite() && v.max.is_finite() && v.min < v.max) {
        return Err(FisError::BadUniverse {
            variable: v.name.clone(),
            min: v.min,
            max: v.max,
        });
    }
    if v.terms.is_empty() || v.terms.len() > MAX_TERMS {
        return Err(FisError::TermCount {
            variable: v.name.clone(),
            count: v.terms.len(),
        });
    }
    for (k, t) in v.terms.iter().enumerate() {
        if v.terms[..k].iter().any(|u| u.name == t.name) {
            return Err(FisError::DuplicateName {
                name: format!("{}.{}", v.name, t.name),
            });
        }
        t.mf.validate().map_err(|source| FisError::BadTerm {
            variable: v.name.clone(),
            term: t.name.clone(),
            source,
        })?;
        if is_output && !t.mf.is_piecewise_linear() {
            return Err(FisError::GaussianOutput {
                variable: v.name.clone(),
                term: t.name.clone(),
            });
        }
    }
    Ok(())
}

/// Rule `r`: one antecedent per input and one consequent per output, each naming a term
/// the variable has, at least one of each given, and a weight in `[0, 1]`.
fn check_rule(
    r: usize,
    rule: &Rule,
    inputs: &[Variable],
    outputs: &[Variable],
) -> Result<(), FisError> {
    for (what, refs, vars) in [
        ("antecedents", &rule.antecedents, inputs),
        ("consequents", &rule.consequents, outputs),
    ] {
        if refs.len() != vars.len() {
            return Err(FisError::RuleArity {
                rule: r,
                what,
                expected: vars.len(),
                got: refs.len(),
            });
        }
        for (idx, var) in refs.iter().zip(vars.iter()) {
            if let Some(i) = *idx {
                if i >= var.terms.len() {
                    return Err(FisError::RuleTerm {
                        rule: r,
                        variable: var.name.clone(),
                        index: i,
                    });
                }
            }
        }
    }
    if rule.antecedents.iter().all(Option::is_none) || rule.consequents.iter().all(Option::is_none)
    {
        return Err(FisError::EmptyRule { rule: r });
    }
    if !(0.0..=1.0).contains(&rule.weight) {
        return Err(FisError::RuleWeight {
            rule: r,
            weight: rule.weight,
        });
    }
    Ok(())
}
