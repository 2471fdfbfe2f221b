//! The constraint language of `[constraints]`, `--where` and `[schedule]`:
//! `EXPR OP EXPR` with `OP` one of `<=`, `>=`, `<`, `>` (the strict forms
//! mean the same on continuous outputs), `==` or `!=`, and `EXPR` arithmetic (`+ - * /`,
//! parentheses, unary minus, numbers such as `0.0254` or `1e-3`) over
//! variable names: output columns (`travel_rms`), grid columns
//! (`actuator.load_resistance`) or, where a caller provides them, values of
//! a reference design (`baseline.a_w_rms`).
//!
//! Examples: `tire_load_ratio <= 0.333`, `travel_rms * 3 <= 0.0254`,
//! `power_mean >= 0`, `a_w_rms <= 1.05 * baseline.a_w_rms`,
//! `actuator.motor_constant == 209.6`, `road.speed != 30`.
//!
//! **Equality of floats.** `a == b` holds when
//! `|a − b| ≤ EQ_RELATIVE_TOLERANCE · max(|a|, |b|)` (1e-9: grid values read
//! back from a CSV are exact, so this only forgives the rounding of
//! arithmetic such as `0.1 * 3 == 0.3`); `0 == -0`. `a != b` is its negation.
//! A missing value (an empty cell) satisfies neither.
//!
//! Unknown names are errors that suggest the closest known name
//! ([`ParseError::suggest`], [`closest_name`]).

use std::fmt;

/// An arithmetic expression.
#[derive(Debug, Clone, PartialEq)]
pub enum Expr {
    Number(f64),
    Var(String),
    Neg(Box<Expr>),
    Binary(Box<Expr>, char, Box<Expr>),
}

/// Comparison of a constraint.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Relation {
    /// `<=` (or `<`)
    AtMost,
    /// `>=` (or `>`)
    AtLeast,
    /// `==` (within [`EQ_RELATIVE_TOLERANCE`])
    Equal,
    /// `!=` (not within [`EQ_RELATIVE_TOLERANCE`])
    NotEqual,
}

/// Relative tolerance of `==` and `!=` (see the module docs).
pub const EQ_RELATIVE_TOLERANCE: f64 = 1e-9;

impl Relation {
    /// Signed slack of `l OP r`: ≥ 0 when it holds (`r - l` for `<=`), and
    /// strictly negative when it does not; NaN if a side is NaN.
    pub fn slack(self, l: f64, r: f64) -> f64 {
        match self {
            Relation::AtMost => r - l,
            Relation::AtLeast => l - r,
            Relation::Equal | Relation::NotEqual => {
                let tol = EQ_RELATIVE_TOLERANCE * l.abs().max(r.abs());
                let d = (l - r).abs();
                let s = if self == Relation::Equal {
                    tol - d
                } else {
                    d - tol
                };
                if s == 0.0 && self == Relation::NotEqual {
                    // Exactly at the tolerance (e.g. 0 != 0): does not hold.
                    -f64::MIN_POSITIVE
                } else {
                    s
                }
            }
        }
    }
}

/// `lhs OP rhs`.
#[derive(Debug, Clone, PartialEq)]
pub struct Constraint {
    pub lhs: Expr,
    pub relation: Relation,
    pub rhs: Expr,
    /// The text it was parsed from.
    pub text: String,
}

/// A parse error with the character position it refers to.
#[derive(Debug, Clone, PartialEq)]
pub struct ParseError {
    pub text: String,
    pub position: usize,
    pub message: String,
}

impl fmt::Display for ParseError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        // One line, whatever the text: control characters escaped, a
        // long text shortened around the position.
        let chars: Vec<char> = self.text.chars().collect();
        let text: String = if chars.len() > 80 {
            let start = self.position.saturating_sub(40).min(chars.len() - 80);
            let part: String = chars[start..start + 80].iter().collect();
            format!("...{part}...")
        } else {
            self.text.clone()
        };
        write!(
            f,
            "in \"{}\" at character {}: {}",
            text.escape_debug(),
            self.position + 1,
            self.message
        )
    }
}

impl std::error::Error for ParseError {}

impl ParseError {
    /// The unknown name this error is about, if it is an unknown-name error.
    pub fn unknown_name(&self) -> Option<&str> {
        let rest = self.message.strip_prefix("unknown column \"")?;
        Some(&rest[..rest.find('"')?])
    }

    /// Adds `did you mean "X"?` for an unknown name, X the closest of
    /// `candidates` ([`closest_name`]); other errors are returned unchanged.
    pub fn suggest<'a>(mut self, candidates: impl IntoIterator<Item = &'a str>) -> ParseError {
        if let Some(best) = self
            .unknown_name()
            .and_then(|n| closest_name(n, candidates))
        {
            self.message
                .push_str(&format!(" (did you mean \"{best}\"?)"));
        }
        self
    }
}

/// Edit distance (Levenshtein, case-insensitive, a transposition of two
/// neighbours counting as one edit) between `a` and `b`.
pub fn edit_distance(a: &str, b: &str) -> usize {
    let a: Vec<char> = a.to_lowercase().chars().collect();
    let b: Vec<char> = b.to_lowercase().chars().collect();
    let mut prev2 = vec![0usize; b.len() + 1];
    let mut prev: Vec<usize> = (0..=b.len()).collect();
    for i in 1..=a.len() {
        let mut cur = vec![i; b.len() + 1];
        for j in 1..=b.len() {
            let cost = usize::from(a[i - 1] != b[j - 1]);
            cur[j] = (prev[j] + 1).min(cur[j - 1] + 1).min(prev[j - 1] + cost);
            if i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1] {
                cur[j] = cur[j].min(prev2[j - 2] + 1);
            }
        }
        prev2 = std::mem::replace(&mut prev, cur);
    }
    prev[b.len()]
}

/// The candidate closest to `name`: the smallest [`edit_distance`], or,
/// failing a close one, a candidate that contains `name` or that `name`
/// contains (`power` → `power_mean`); the first in order on ties. `None`
/// when nothing is within a third of the longer name's length (at least 2)
/// edits, fewer than the name's own length; containment needs 4 characters.
pub fn closest_name<'a>(
    name: &str,
    candidates: impl IntoIterator<Item = &'a str>,
) -> Option<&'a str> {
    let mut best: Option<(usize, &'a str)> = None;
    let mut containing: Option<&'a str> = None;
    let lower = name.to_lowercase();
    for c in candidates {
        if c == name {
            continue;
        }
        let d = edit_distance(name, c);
        let limit = (name.chars().count().max(c.chars().count()) / 3).max(2);
        // A suggestion must keep part of the name (`c` is not "close" to `a`).
        if d <= limit && d < name.chars().count() && best.is_none_or(|(bd, _)| d < bd) {
            best = Some((d, c));
        }
        let cl = c.to_lowercase();
        if containing.is_none()
            && lower.chars().count() >= 4
            && (cl.contains(&lower) || lower.contains(&cl))
        {
            containing = Some(c);
        }
    }
    best.map(|(_, c)| c).or(containing)
}

impl Expr {
    /// Parses an expression; `is_known(name)` decides which variables exist.
    pub fn parse(text: &str, is_known: impl Fn(&str) -> bool) -> Result<Expr, ParseError> {
        let mut p = Parser::new(text);
        let e = p.expr(&is_known)?;
        p.skip_space();
        if p.pos < p.chars.len() {
            return Err(p.error("unexpected text after the expression"));
        }
        Ok(e)
    }

    /// Value with variables from `lookup` (NaN if a variable has no value).
    pub fn eval(&self, lookup: &impl Fn(&str) -> Option<f64>) -> f64 {
        match self {
            Expr::Number(v) => *v,
            Expr::Var(name) => lookup(name).unwrap_or(f64::NAN),
            Expr::Neg(e) => -e.eval(lookup),
            Expr::Binary(a, op, b) => {
                let (a, b) = (a.eval(lookup), b.eval(lookup));
                match op {
                    '+' => a + b,
                    '-' => a - b,
                    '*' => a * b,
                    _ => a / b,
                }
            }
        }
    }

    /// Names of the variables used, in order of appearance.
    pub fn variables(&self) -> Vec<&str> {
        let mut out = Vec::new();
        self.collect(&mut out);
        out
    }

    fn collect<'a>(&'a self, out: &mut Vec<&'a str>) {
        match self {
            Expr::Number(_) => {}
            Expr::Var(n) => {
                if !out.contains(&n.as_str()) {
                    out.push(n)
                }
            }
            Expr::Neg(e) => e.collect(out),
            Expr::Binary(a, _, b) => {
                a.collect(out);
                b.collect(out);
            }
        }
    }
}

impl Constraint {
    /// Parses `EXPR OP EXPR`; `is_known(name)` decides which variables exist.
    pub fn parse(text: &str, is_known: impl Fn(&str) -> bool) -> Result<Constraint, ParseError> {
        let mut p = Parser::new(text);
        let lhs = p.expr(&is_known)?;
        p.skip_space();
        let relation = match (p.peek(), p.peek_at(1)) {
            (Some('<'), Some('=')) => {
                p.pos += 2;
                Relation::AtMost
            }
            (Some('>'), Some('=')) => {
                p.pos += 2;
                Relation::AtLeast
            }
            (Some('<'), _) => {
                p.pos += 1;
                Relation::AtMost
            }
            (Some('>'), _) => {
                p.pos += 1;
                Relation::AtLeast
            }
            (Some('='), Some('=')) => {
                p.pos += 2;
                Relation::Equal
            }
            (Some('!'), Some('=')) => {
                p.pos += 2;
                Relation::NotEqual
            }
            _ => return Err(p.error(
                "expected a comparison <=, >=, <, >, == or != (e.g. \"tire_load_ratio <= 0.333\")",
            )),
        };
        let rhs = p.expr(&is_known)?;
        p.skip_space();
        if p.pos < p.chars.len() {
            return Err(p.error("unexpected text after the constraint"));
        }
        Ok(Constraint {
            lhs,
            relation,
            rhs,
            text: text.trim().to_string(),
        })
    }

    /// Signed slack: ≥ 0 when satisfied (`rhs - lhs` for `<=`), NaN if a
    /// variable has no value.
    pub fn slack(&self, lookup: &impl Fn(&str) -> Option<f64>) -> f64 {
        let (l, r) = (self.lhs.eval(lookup), self.rhs.eval(lookup));
        self.relation.slack(l, r)
    }

    /// Whether the constraint holds (false when a value is missing).
    pub fn holds(&self, lookup: &impl Fn(&str) -> Option<f64>) -> bool {
        self.slack(lookup) >= 0.0
    }

    /// Variables used on either side.
    pub fn variables(&self) -> Vec<&str> {
        let mut v = self.lhs.variables();
        for name in self.rhs.variables() {
            if !v.contains(&name) {
                v.push(name);
            }
        }
        v
    }
}

/// Deepest nesting of parentheses and unary minus an expression may have.
pub const MAX_NESTING: usize = 64;

/// Most numbers, names and operators an expression may have (bounds the
/// depth of its tree, and so the recursion of evaluation).
pub const MAX_TERMS: usize = 1000;

struct Parser {
    text: String,
    chars: Vec<char>,
    pos: usize,
    /// Current nesting depth.
    depth: usize,
    /// Nodes built so far.
    nodes: usize,
}

impl Parser {
    fn new(text: &str) -> Parser {
        Parser {
            text: text.to_string(),
            chars: text.chars().collect(),
            pos: 0,
            depth: 0,
            nodes: 0,
        }
    }

    fn error(&self, message: &str) -> ParseError {
        ParseError {
            text: self.text.clone(),
            position: self.pos,
            message: message.to_string(),
        }
    }

    fn peek(&self) -> Option<char> {
        self.chars.get(self.pos).copied()
    }

    fn peek_at(&self, k: usize) -> Option<char> {
        self.chars.get(self.pos + k).copied()
    }

    fn skip_space(&mut self) {
        while self.peek().is_some_and(char::is_whitespace) {
            self.pos += 1;
        }
    }

    fn expr(&mut self, known: &impl Fn(&str) -> bool) -> Result<Expr, ParseError> {
        let mut e = self.term(known)?;
        loop {
            self.skip_space();
            match self.peek() {
                Some(op @ ('+' | '-')) => {
                    self.count_node()?;
                    self.pos += 1;
                    let rhs = self.term(known)?;
                    e = Expr::Binary(Box::new(e), op, Box::new(rhs));
                }
                _ => return Ok(e),
            }
        }
    }

    fn term(&mut self, known: &impl Fn(&str) -> bool) -> Result<Expr, ParseError> {
        let mut e = self.factor(known)?;
        loop {
            self.skip_space();
            match self.peek() {
                Some(op @ ('*' | '/')) => {
                    self.count_node()?;
                    self.pos += 1;
                    let rhs = self.factor(known)?;
                    e = Expr::Binary(Box::new(e), op, Box::new(rhs));
                }
                _ => return Ok(e),
            }
        }
    }

    /// Counts one node, refusing an expression past [`MAX_TERMS`].
    fn count_node(&mut self) -> Result<(), ParseError> {
        self.nodes += 1;
        if self.nodes > MAX_TERMS {
            return Err(self.error(&format!(
                "expression too long (more than {MAX_TERMS} numbers, names and operators)"
            )));
        }
        Ok(())
    }

    fn factor(&mut self, known: &impl Fn(&str) -> bool) -> Result<Expr, ParseError> {
        self.skip_space();
        self.count_node()?;
        if matches!(self.peek(), Some('-' | '(')) {
            if self.depth == MAX_NESTING {
                return Err(self.error(&format!(
                    "nested too deeply (more than {MAX_NESTING} levels of parentheses or unary minus)"
                )));
            }
            self.depth += 1;
            let e = self.atom(known);
            self.depth -= 1;
            return e;
        }
        self.atom(known)
    }

    fn atom(&mut self, known: &impl Fn(&str) -> bool) -> Result<Expr, ParseError> {
        match self.peek() {
            Some('-') => {
                self.pos += 1;
                Ok(Expr::Neg(Box::new(self.factor(known)?)))
            }
            Some('(') => {
                self.pos += 1;
                let e = self.expr(known)?;
                self.skip_space();
                if self.peek() != Some(')') {
                    return Err(self.error("expected )"));
                }
                self.pos += 1;
                Ok(e)
            }
            Some(c) if c.is_ascii_digit() || c == '.' => self.number(),
            Some(c) if c.is_alphabetic() || c == '_' => self.variable(known),
            Some(c) => Err(self.error(&format!("unexpected '{c}'"))),
            None => Err(self.error("expected a number or a column name")),
        }
    }

    fn number(&mut self) -> Result<Expr, ParseError> {
        let start = self.pos;
        while let Some(c) = self.peek() {
            let exponent_sign = (c == '-' || c == '+')
                && matches!(self.chars.get(self.pos.wrapping_sub(1)), Some('e' | 'E'));
            if c.is_ascii_digit() || c == '.' || c == 'e' || c == 'E' || exponent_sign {
                self.pos += 1;
            } else {
                break;
            }
        }
        let text: String = self.chars[start..self.pos].iter().collect();
        text.parse().map(Expr::Number).map_err(|_| ParseError {
            text: self.text.clone(),
            position: start,
            message: format!("\"{text}\" is not a number"),
        })
    }

    fn variable(&mut self, known: &impl Fn(&str) -> bool) -> Result<Expr, ParseError> {
        let start = self.pos;
        while self
            .peek()
            .is_some_and(|c| c.is_alphanumeric() || c == '_' || c == '.')
        {
            self.pos += 1;
        }
        let name: String = self.chars[start..self.pos].iter().collect();
        if !known(&name) {
            return Err(ParseError {
                text: self.text.clone(),
                position: start,
                message: format!("unknown column \"{name}\""),
            });
        }
        Ok(Expr::Var(name))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn known(n: &str) -> bool {
        ["travel_rms", "power_mean", "a_w_rms", "baseline.a_w_rms"].contains(&n)
    }

    #[test]
    fn parses_and_evaluates_with_precedence() {
        let c = Constraint::parse("travel_rms * 3 <= 0.0254", known).unwrap();
        let at = |t: f64| move |n: &str| (n == "travel_rms").then_some(t);
        assert!(c.holds(&at(0.008)));
        assert!(!c.holds(&at(0.009)));
        assert!((c.slack(&at(0.008)) - (0.0254 - 0.024)).abs() < 1e-15);
        let e = Expr::parse("1 + 2 * 3 - -4 / 2", known).unwrap();
        assert_eq!(e.eval(&|_| None), 9.0);
        let e = Expr::parse("(1 + 2) * 3e-1", known).unwrap();
        assert!((e.eval(&|_| None) - 0.9).abs() < 1e-15);
        let c = Constraint::parse("a_w_rms <= 1.05 * baseline.a_w_rms", known).unwrap();
        assert_eq!(c.variables(), vec!["a_w_rms", "baseline.a_w_rms"]);
        let c = Constraint::parse("power_mean > 0", known).unwrap();
        assert_eq!(c.relation, Relation::AtLeast);
        assert!(
            !c.holds(&|_| None),
            "missing values never satisfy a constraint"
        );
    }

    #[test]
    fn errors_name_the_problem_and_position() {
        let e = Constraint::parse("travel_rmss <= 1", known).unwrap_err();
        assert!(e.message.contains("unknown column \"travel_rmss\""));
        assert_eq!(e.position, 0);
        let e = Constraint::parse("travel_rms = 1", known).unwrap_err();
        assert!(e.message.contains("expected a comparison"));
        assert!(e.message.contains("=="));
        assert_eq!(e.position, 11);
        let e = Constraint::parse("travel_rms <= 1 2", known).unwrap_err();
        assert!(e.message.contains("unexpected text"));
        assert!(Constraint::parse("travel_rms <= (1", known).is_err());
        assert!(Constraint::parse("<= 1", known).is_err());
        assert!(Constraint::parse("travel_rms <= 1e", known).is_err());
    }

    #[test]
    fn equality_has_a_relative_tolerance() {
        let c = Constraint::parse("travel_rms == 0.3", known).unwrap();
        assert_eq!(c.relation, Relation::Equal);
        let at = |t: f64| move |n: &str| (n == "travel_rms").then_some(t);
        assert!(c.holds(&at(0.3)));
        assert!(
            c.holds(&at(0.1 * 3.0)),
            "0.1 * 3 rounds to 0.30000000000000004"
        );
        assert!(c.holds(&at(0.3 * (1.0 + 0.9e-9))));
        assert!(!c.holds(&at(0.3 * (1.0 + 1.1e-9))));
        assert!(!c.holds(&at(0.31)));
        assert!(!c.holds(&|_| None), "a missing value is not equal");
        let n = Constraint::parse("travel_rms != 0.3", known).unwrap();
        assert_eq!(n.relation, Relation::NotEqual);
        assert!(!n.holds(&at(0.3)));
        assert!(!n.holds(&at(0.1 * 3.0)));
        assert!(n.holds(&at(0.31)));
        assert!(!n.holds(&|_| None), "a missing value is not unequal either");
        let z = Constraint::parse("travel_rms == 0", known).unwrap();
        assert!(z.holds(&at(0.0)) && z.holds(&at(-0.0)));
        assert!(!z.holds(&at(1e-300)), "zero is equal only to zero");
        let nz = Constraint::parse("travel_rms != 0", known).unwrap();
        assert!(!nz.holds(&at(0.0)) && !nz.holds(&at(-0.0)));
        assert!(nz.holds(&at(1e-300)));
        assert!(Constraint::parse("travel_rms = = 1", known).is_err());
        assert!(Constraint::parse("travel_rms ! 1", known).is_err());
    }

    #[test]
    fn unknown_names_suggest_the_closest() {
        let names = [
            "travel_rms",
            "power_mean",
            "a_w_rms",
            "actuator.load_resistance",
        ];
        let e = Constraint::parse("travel_rmss <= 1", known)
            .unwrap_err()
            .suggest(names);
        assert!(
            e.message.ends_with("(did you mean \"travel_rms\"?)"),
            "{}",
            e.message
        );
        let e = Constraint::parse("powr_mean >= 0", known)
            .unwrap_err()
            .suggest(names);
        assert!(
            e.message.contains("did you mean \"power_mean\""),
            "{}",
            e.message
        );
        let e = Constraint::parse("power >= 0", known)
            .unwrap_err()
            .suggest(names);
        assert!(
            e.message.contains("did you mean \"power_mean\""),
            "{}",
            e.message
        );
        let e = Constraint::parse("zzzzzzzz >= 0", known)
            .unwrap_err()
            .suggest(names);
        assert!(!e.message.contains("did you mean"), "{}", e.message);
        assert_eq!(
            closest_name("actuator.load_resistence", names),
            Some("actuator.load_resistance")
        );
        assert_eq!(closest_name("a_wrms", names), Some("a_w_rms"));
        assert_eq!(edit_distance("ab", "ba"), 1);
        assert_eq!(edit_distance("kitten", "sitting"), 3);
    }
}
