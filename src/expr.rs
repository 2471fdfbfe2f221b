//! The constraint language of `[constraints]`, `--where` and `[schedule]`:
//! `EXPR OP EXPR` with `OP` one of `<=`, `>=`, `<`, `>` (the strict forms
//! mean the same on continuous outputs), and `EXPR` arithmetic (`+ - * /`,
//! parentheses, unary minus, numbers such as `0.0254` or `1e-3`) over
//! variable names: output columns (`travel_rms`), grid columns
//! (`actuator.load_resistance`) or, where a caller provides them, values of
//! a reference design (`baseline.a_w_rms`).
//!
//! Examples: `tire_load_ratio <= 0.333`, `travel_rms * 3 <= 0.0254`,
//! `power_mean >= 0`, `a_w_rms <= 1.05 * baseline.a_w_rms`.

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
            _ => {
                return Err(p.error(
                    "expected a comparison <=, >=, < or > (e.g. \"tire_load_ratio <= 0.333\")",
                ))
            }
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
        match self.relation {
            Relation::AtMost => r - l,
            Relation::AtLeast => l - r,
        }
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
        assert_eq!(e.position, 11);
        let e = Constraint::parse("travel_rms <= 1 2", known).unwrap_err();
        assert!(e.message.contains("unexpected text"));
        assert!(Constraint::parse("travel_rms <= (1", known).is_err());
        assert!(Constraint::parse("<= 1", known).is_err());
        assert!(Constraint::parse("travel_rms <= 1e", known).is_err());
    }
}
