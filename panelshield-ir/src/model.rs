//! The compiled device model: variables, controls, actions (Trans), the
//! abstraction Abs and the labeling Λ.

use std::fmt;

use serde::Serialize;

use crate::Tri;
use crate::ids::{ActionId, ControlId, DerivedId, FnvMap, SymbolId, VarId};
use crate::plan::{ArgRef, Plan, PrimitiveKind, Step};
use crate::prop::{Atom, CmpOp, Literal, Prop, StepArg, StepFacts};
use crate::run::Run;
use crate::state::{Ambiguity, AmbiguityReason, Snapshot, Value};
use crate::text::escape;

/// `none` for an empty list, else the items joined with `, `.
fn listing<S: AsRef<str>>(items: &[S]) -> String {
    if items.is_empty() {
        "none".into()
    } else {
        items
            .iter()
            .map(AsRef::as_ref)
            .collect::<Vec<_>>()
            .join(", ")
    }
}

/// Why a step does not resolve against a panel model
/// ([`Model::resolve_step`]). Names from the step are printed escaped
/// ([`escape`]).
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum StepError {
    /// The plan has more than [`crate::MAX_PLAN_STEPS`] steps (reported at
    /// the first step beyond the limit).
    #[error("{}", crate::plan::too_long(*steps))]
    PlanTooLong {
        /// The plan's length.
        steps: usize,
    },
    /// A value the step carries is not one it may carry (a set-point that
    /// is not finite, a wait out of its range: [`Step::check_values`]).
    #[error("{0}")]
    Value(&'static str),
    /// The step names a control the panel does not have.
    #[error(
        "unknown control `{}`; controls that take `{primitive}`: {}",
        escape(control),
        listing(fitting)
    )]
    UnknownControl {
        /// The name in the step.
        control: String,
        /// The step's primitive.
        primitive: PrimitiveKind,
        /// The panel's controls that take that primitive.
        fitting: Vec<String>,
    },
    /// The control does not take the step's primitive.
    #[error(
        "`{primitive}` cannot act on {kind} `{}` (it takes {})",
        escape(control),
        takes.join(", ")
    )]
    WrongControl {
        /// The step's primitive.
        primitive: PrimitiveKind,
        /// The control.
        control: String,
        /// The control's kind.
        kind: &'static str,
        /// The primitives the control takes.
        takes: Vec<&'static str>,
    },
    /// The argument is not one of the control's positions, modes, actions
    /// or conditions.
    #[error(
        "`{}` is not a {what} of this control; expected one of {}",
        escape(arg),
        listing(options)
    )]
    BadArgument {
        /// The argument in the step.
        arg: String,
        /// What it should be: `position`, `mode`, `action`, `condition`.
        what: &'static str,
        /// The values it may take.
        options: Vec<String>,
    },
    /// A set-point's unit is not the control's.
    #[error("unit `{}` does not match the control's unit `{want}`", escape(unit))]
    Unit {
        /// The unit in the step.
        unit: String,
        /// The control's unit.
        want: String,
    },
    /// The model has no action for the step, so it cannot be verified.
    #[error("the panel model defines no effect for `{step}`; this step cannot be verified")]
    NoEffect {
        /// The step, printed.
        step: String,
    },
    /// A number the step puts into a variable is outside its range.
    #[error(
        "`{step}`: {value} {unit} is outside the declared range [{min}, {max}] {unit} of `{variable}`"
    )]
    OutOfRange {
        /// The step, printed.
        step: String,
        /// The number.
        value: f64,
        /// The variable's unit.
        unit: String,
        /// The variable's declared minimum.
        min: f64,
        /// The variable's declared maximum.
        max: f64,
        /// The variable receiving it.
        variable: String,
    },
    /// A name the step puts into an enumeration is not one of its values.
    #[error(
        "`{step}`: `{}` is not a value of `{variable}` (its values: {})",
        escape(value),
        values.join(", ")
    )]
    NotAValue {
        /// The step, printed.
        step: String,
        /// The name.
        value: String,
        /// The variable receiving it.
        variable: String,
        /// The variable's values.
        values: Vec<String>,
    },
    /// The step gives a variable an argument of the wrong type.
    #[error("`{step}` gives {given} to `{variable}`, which takes {wants}")]
    ArgType {
        /// The step, printed.
        step: String,
        /// What it gives: `a number`, `a name`, `no argument`.
        given: &'static str,
        /// The variable receiving it.
        variable: String,
        /// What the variable takes.
        wants: &'static str,
    },
}

/// The role a variable plays; checkers and linters use it (the FSM takes
/// its modes from variables with role `mode`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Role {
    /// A mode-like variable (control place, source, direction, drive state).
    Mode,
    /// An interlock: while active, operations are prevented.
    Interlock,
    /// A permissive: must hold before a sequence may proceed.
    Permissive,
    /// An alarm or trip.
    Alarm,
    /// An indicator lamp.
    Lamp,
    /// A measured quantity.
    Reading,
    /// An entered parameter.
    Setpoint,
    /// Procedural memory not shown by the panel (what was checked, waited).
    Memory,
    /// Any other device state.
    State,
}

impl Role {
    pub(crate) fn parse(s: &str) -> Option<Role> {
        Some(match s {
            "mode" => Role::Mode,
            "interlock" => Role::Interlock,
            "permissive" => Role::Permissive,
            "alarm" => Role::Alarm,
            "lamp" => Role::Lamp,
            "reading" => Role::Reading,
            "setpoint" => Role::Setpoint,
            "memory" => Role::Memory,
            "state" => Role::State,
            _ => return None,
        })
    }
    pub(crate) const NAMES: &'static str =
        "mode, interlock, permissive, alarm, lamp, reading, setpoint, memory, state";
}

/// A named interval of a numeric variable (inclusive bounds).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Band {
    /// The band's name (`LOW`, `NORMAL`).
    pub name: String,
    /// Lower bound.
    pub min: f64,
    /// Upper bound.
    pub max: f64,
}

/// The type of a state variable.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(tag = "type", rename_all = "snake_case")]
pub enum VarType {
    /// true / false.
    Bool,
    /// One of the named values.
    Enum {
        /// The values, in declaration order.
        values: Vec<String>,
    },
    /// A number with a unit, a physical range and optional bands.
    Number {
        /// The unit (`Hz`, `bar`, `°C`).
        unit: String,
        /// The valid range; a reading outside it is ambiguous.
        min: f64,
        /// Upper end of the range.
        max: f64,
        /// Named bands; when present a reading outside every band is
        /// ambiguous.
        bands: Vec<Band>,
        /// Reading tolerance: a reading r becomes `[r - tol, r + tol]`.
        tolerance: f64,
    },
}

/// Where Abs takes a variable's value from.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(tag = "from", rename_all = "snake_case")]
pub enum Observe {
    /// `readings.NAME` of the snapshot.
    Reading,
    /// `bits.NAME`.
    Bit,
    /// `states.NAME`.
    State,
    /// Bit `bit` of `words.WORD`.
    WordBit {
        /// The word's name.
        word: String,
        /// The bit (0 = least significant).
        bit: u32,
    },
    /// Not observable: starts at the spec's declared initial value.
    None {
        /// The initial value.
        #[serde(skip)]
        initial: Value,
    },
}

/// A state variable.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Variable {
    /// The name atoms use.
    pub name: String,
    /// Its type.
    #[serde(flatten)]
    pub ty: VarType,
    /// Its role.
    pub role: Role,
    /// Where its initial value comes from.
    pub observe: Observe,
    /// One line for humans.
    pub description: String,
}

impl Variable {
    /// Render a value of this variable.
    pub fn show(&self, v: Value) -> String {
        match (v, &self.ty) {
            (Value::Unknown, _) => "?".into(),
            (Value::Bool(b), _) => b.to_string(),
            (Value::Enum(i), VarType::Enum { values }) => values
                .get(i as usize)
                .cloned()
                .unwrap_or_else(|| format!("#{i}")),
            (Value::Num { lo, hi }, VarType::Number { unit, .. }) if lo == hi => {
                format!("{lo} {unit}")
            }
            (Value::Num { lo, hi }, VarType::Number { unit, .. }) => format!("[{lo}, {hi}] {unit}"),
            (v, _) => format!("{v:?}"),
        }
    }

    /// A value of this variable as typed JSON: `null` when unknown, a
    /// boolean, the enumeration value's name, a number when exact, and
    /// `{"lo": …, "hi": …}` for an interval (the unit is the variable's).
    pub fn value_json(&self, v: Value) -> serde_json::Value {
        match (v, &self.ty) {
            (Value::Bool(b), _) => serde_json::Value::Bool(b),
            (Value::Enum(i), VarType::Enum { values }) => values
                .get(usize::from(i))
                .map_or(serde_json::Value::Null, |n| {
                    serde_json::Value::String(n.clone())
                }),
            (Value::Num { lo, hi }, _) if lo == hi => serde_json::json!(lo),
            (Value::Num { lo, hi }, _) => serde_json::json!({ "lo": lo, "hi": hi }),
            _ => serde_json::Value::Null,
        }
    }

    /// Index of an enumeration value.
    pub fn value_index(&self, name: &str) -> Option<u16> {
        match &self.ty {
            VarType::Enum { values } => values.iter().position(|v| v == name).map(|i| i as u16),
            _ => None,
        }
    }
}

/// The physical kind of a control.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ControlKind {
    /// A push button.
    Button,
    /// A rotary selector with named positions.
    Selector,
    /// A two-position toggle or key switch.
    Toggle,
    /// A continuous knob or keypad entry for a set-point.
    Knob,
    /// A lamp.
    Indicator,
    /// A numeric or text display.
    Display,
}

impl ControlKind {
    pub(crate) fn parse(s: &str) -> Option<ControlKind> {
        Some(match s {
            "button" => ControlKind::Button,
            "selector" => ControlKind::Selector,
            "toggle" => ControlKind::Toggle,
            "knob" => ControlKind::Knob,
            "indicator" => ControlKind::Indicator,
            "display" => ControlKind::Display,
            _ => return None,
        })
    }

    /// The snake_case name.
    pub fn name(self) -> &'static str {
        match self {
            ControlKind::Button => "button",
            ControlKind::Selector => "selector",
            ControlKind::Toggle => "toggle",
            ControlKind::Knob => "knob",
            ControlKind::Indicator => "indicator",
            ControlKind::Display => "display",
        }
    }

    /// The primitives that may act on a control of this kind.
    pub fn primitives(self) -> &'static [PrimitiveKind] {
        use PrimitiveKind::*;
        match self {
            ControlKind::Button => &[ControlTrigger],
            ControlKind::Selector => &[Selector, ModeSwitch],
            ControlKind::Toggle => &[ControlTrigger, ModeSwitch],
            ControlKind::Knob => &[SetPoint],
            ControlKind::Indicator | ControlKind::Display => &[SafetyCheck, Observe],
        }
    }
}

/// A control on the panel.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Control {
    /// The id steps use.
    pub id: String,
    /// Its kind.
    pub kind: ControlKind,
    /// The label printed on the panel.
    pub label: String,
    /// Named positions (selectors, toggles).
    pub positions: Vec<String>,
    /// Unit of a knob's set-point.
    pub unit: Option<String>,
    /// The variable an indicator or display shows.
    pub shows: Option<VarId>,
    /// One line for humans.
    pub description: String,
}

/// What an effect assigns.
#[derive(Clone, Debug, PartialEq)]
pub enum Effect {
    /// A constant value.
    Const(Value),
    /// The step's parameter (`"$arg"`): a number, or a name that is a value
    /// of the (enumeration) variable.
    Arg,
}

/// One guarded case of an action: when `when` holds, assign `set`.
#[derive(Clone, Debug, PartialEq)]
pub struct Case {
    /// The guard; `None` is the default case (always last).
    pub when: Option<Prop>,
    /// The guard's text as written.
    pub when_text: Option<String>,
    /// The assignments.
    pub set: Vec<(VarId, Effect)>,
}

/// The semantics of one primitive on one control: a list of guarded cases,
/// the first that holds applies. The last case is always unconditional, so
/// Trans is total on the steps an action accepts.
#[derive(Clone, Debug, PartialEq)]
pub struct Action {
    /// The action's id.
    pub id: String,
    /// The primitive.
    pub primitive: PrimitiveKind,
    /// The control (`None` for `wait`).
    pub control: Option<ControlId>,
    /// The specific argument this action is for, `None` for any.
    pub arg: Option<SymbolId>,
    /// The cases.
    pub cases: Vec<Case>,
    /// One line for humans.
    pub description: String,
}

/// A manual clause: the evidence a rule cites.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Clause {
    /// The clause id.
    pub id: String,
    /// The document it comes from (by kind, e.g. "drive operating manual").
    pub document: String,
    /// The section.
    pub section: String,
    /// The clause text, in the project's own words.
    pub text: String,
}

/// A plan step resolved against the model.
#[derive(Clone, Debug, PartialEq)]
pub struct ResolvedStep {
    /// The step as written.
    pub step: Step,
    /// Its facts for the labeling.
    pub facts: StepFacts,
    /// The action that gives it semantics.
    pub action: ActionId,
}

/// A step the model cannot give semantics to, or that does not fit its
/// control.
/// In JSON the error is its message, under `message`.
#[derive(Clone, Debug, PartialEq, Serialize, thiserror::Error)]
#[error("step {index} `{step}`: {error}")]
pub struct PlanError {
    /// 1-based step index.
    pub index: usize,
    /// The step, printed.
    pub step: String,
    /// What is wrong and what was expected.
    #[serde(rename = "message", serialize_with = "as_message")]
    pub error: StepError,
}

/// A value serialized as its message ([`fmt::Display`]).
fn as_message<T: fmt::Display, S: serde::Serializer>(v: &T, s: S) -> Result<S::Ok, S::Error> {
    s.collect_str(v)
}

/// Every error of one plan.
#[derive(Clone, Debug, PartialEq, Serialize, thiserror::Error)]
#[error("{}", .0.iter().map(|e| e.to_string()).collect::<Vec<_>>().join("\n"))]
pub struct PlanErrors(pub Vec<PlanError>);

/// A malformed snapshot (bad input, not ambiguity).
#[derive(Clone, Debug, PartialEq, Eq, Serialize, thiserror::Error)]
#[error("{}", .0.join("\n"))]
pub struct SnapshotErrors(pub Vec<String>);

/// Why an atom name could not be resolved.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{0}")]
pub struct AtomError(pub String);

/// A comparison constant must be finite.
fn finite(name: &str, value: f64) -> Result<f64, AtomError> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(AtomError(format!(
            "`{name}` is compared with {value}, which is not a finite number; constants must be finite"
        )))
    }
}

/// `inf`, `infinity`, `nan` in any case: what a user writes for a
/// non-finite constant.
fn is_non_finite_name(s: &str) -> bool {
    matches!(s.to_ascii_lowercase().as_str(), "inf" | "infinity" | "nan")
}

fn not_finite(name: &str, op: CmpOp, s: &str) -> AtomError {
    AtomError(format!(
        "`{name} {} {s}`: `{s}` is not a finite number; constants must be finite",
        op.symbol()
    ))
}

/// A unit `e999` after a number is an exponent the atom syntax does not
/// have: say so.
fn exponent_hint(value: f64, unit: &str) -> String {
    let mut cs = unit.chars();
    let exp = matches!(cs.next(), Some('e' | 'E'))
        && cs.clone().next().is_some()
        && cs.all(|c| c.is_ascii_digit() || c == '+' || c == '-');
    if exp {
        format!(
            "; numbers have no exponent notation (`{value}{unit}` reads as {value} with unit `{unit}`): write the number in full"
        )
    } else {
        String::new()
    }
}

/// The device model of one panel.
#[derive(Clone, Debug)]
pub struct Model {
    pub(crate) name: String,
    pub(crate) confidence_threshold: f64,
    pub(crate) clauses: Vec<Clause>,
    pub(crate) clause_index: FnvMap<String, usize>,
    pub(crate) vars: Vec<Variable>,
    pub(crate) var_index: FnvMap<String, VarId>,
    pub(crate) controls: Vec<Control>,
    pub(crate) control_index: FnvMap<String, ControlId>,
    pub(crate) actions: Vec<Action>,
    pub(crate) action_index: FnvMap<(PrimitiveKind, Option<ControlId>, Option<SymbolId>), ActionId>,
    pub(crate) symbols: Vec<String>,
    pub(crate) symbol_index: FnvMap<String, SymbolId>,
    pub(crate) derived: Vec<Prop>,
    pub(crate) derived_names: Vec<String>,
    pub(crate) derived_text: Vec<String>,
    pub(crate) derived_index: FnvMap<String, DerivedId>,
}

impl Model {
    /// The panel's name.
    pub fn name(&self) -> &str {
        &self.name
    }
    /// Confidence below which an observation is ambiguous.
    pub fn confidence_threshold(&self) -> f64 {
        self.confidence_threshold
    }
    /// The state variables.
    pub fn vars(&self) -> &[Variable] {
        &self.vars
    }
    /// A variable.
    pub fn var(&self, id: VarId) -> &Variable {
        &self.vars[id.index()]
    }
    /// Look a variable up by name.
    pub fn var_id(&self, name: &str) -> Option<VarId> {
        self.var_index.get(name).copied()
    }
    /// The controls.
    pub fn controls(&self) -> &[Control] {
        &self.controls
    }
    /// A control.
    pub fn control(&self, id: ControlId) -> &Control {
        &self.controls[id.index()]
    }
    /// Look a control up by id.
    pub fn control_id(&self, name: &str) -> Option<ControlId> {
        self.control_index.get(name).copied()
    }
    /// The actions.
    pub fn actions(&self) -> &[Action] {
        &self.actions
    }
    /// An action.
    pub fn action(&self, id: ActionId) -> &Action {
        &self.actions[id.index()]
    }
    /// The manual clauses.
    pub fn clauses(&self) -> &[Clause] {
        &self.clauses
    }
    /// Look a clause up by id.
    pub fn clause(&self, id: &str) -> Option<&Clause> {
        self.clause_index.get(id).map(|&i| &self.clauses[i])
    }
    /// The derived atoms' compiled definitions (indexed by [`DerivedId`]).
    pub fn derived(&self) -> &[Prop] {
        &self.derived
    }
    /// Name and definition text of a derived atom.
    pub fn derived_def(&self, id: DerivedId) -> (&str, &str) {
        (
            &self.derived_names[id.index()],
            &self.derived_text[id.index()],
        )
    }
    /// An interned name.
    pub fn symbol(&self, id: SymbolId) -> &str {
        &self.symbols[id.index()]
    }
    /// Look an interned name up.
    pub fn symbol_id(&self, s: &str) -> Option<SymbolId> {
        self.symbol_index.get(s).copied()
    }

    /// Resolve an atom as written (`name` or `name OP value`) into what the
    /// labeling evaluates.
    ///
    /// Names are, in order: the step fields `prim`, `ctl`, `arg` and the
    /// flag `stepped`; derived atoms; variables.
    pub fn resolve_atom(
        &self,
        name: &str,
        cmp: Option<(CmpOp, &Literal)>,
    ) -> Result<Atom, AtomError> {
        let neg_of = |op: CmpOp, what: &str| -> Result<bool, AtomError> {
            match op {
                CmpOp::Eq => Ok(false),
                CmpOp::Ne => Ok(true),
                _ => Err(AtomError(format!(
                    "`{what}` can only be compared with == or !=, not {}",
                    op.symbol()
                ))),
            }
        };
        let ident = |lit: &Literal, what: &str| -> Result<String, AtomError> {
            match lit {
                Literal::Ident(s) => Ok(s.clone()),
                Literal::Number { .. } => Err(AtomError(format!(
                    "`{what}` is compared with a name, not a number"
                ))),
            }
        };
        match (name, cmp) {
            ("stepped", None) => return Ok(Atom::Stepped),
            ("prim", Some((op, lit))) => {
                let negate = neg_of(op, "prim")?;
                let s = ident(lit, "prim")?;
                let kind = PrimitiveKind::from_name(&s).ok_or_else(|| {
                    AtomError(format!(
                        "unknown primitive `{s}`; expected one of {}",
                        PrimitiveKind::ALL.map(|p| p.name()).join(", ")
                    ))
                })?;
                return Ok(Atom::Prim { kind, negate });
            }
            ("ctl", Some((op, lit))) => {
                let negate = neg_of(op, "ctl")?;
                let s = ident(lit, "ctl")?;
                let control = self.control_id(&s).ok_or_else(|| {
                    AtomError(format!(
                        "unknown control `{s}`; the panel has {}",
                        self.list(self.controls.iter().map(|c| c.id.as_str()))
                    ))
                })?;
                return Ok(Atom::Ctl { control, negate });
            }
            ("arg", Some((op, Literal::Number { value, unit }))) => {
                let value = finite(name, *value)?;
                if let Some(u) = unit {
                    let units = self.arg_units();
                    if !units.iter().any(|x| x == u) {
                        return Err(AtomError(format!(
                            "`arg` compared with `{value} {}`: `{}` is not a unit a step's number is in ({}){}",
                            escape(u),
                            escape(u),
                            units.join(", "),
                            exponent_hint(value, u)
                        )));
                    }
                }
                return Ok(Atom::ArgNum { op, rhs: value });
            }
            ("arg", Some((op, Literal::Ident(s)))) if is_non_finite_name(s) => {
                return Err(not_finite(name, op, s));
            }
            ("arg", Some((op, Literal::Ident(s)))) => {
                let negate = neg_of(op, "arg")?;
                let sym = self.symbol_id(s).ok_or_else(|| {
                    AtomError(format!("`{s}` is not a parameter any step of this panel can take (no position, mode, verb or check of that name)"))
                })?;
                return Ok(Atom::ArgSym { sym, negate });
            }
            ("prim" | "ctl" | "arg", None) => {
                return Err(AtomError(format!(
                    "step field `{name}` must be compared, e.g. `{name} == ...`"
                )));
            }
            ("stepped", Some(_)) => {
                return Err(AtomError(
                    "`stepped` is a flag and takes no comparison".into(),
                ));
            }
            _ => {}
        }
        if let Some(&d) = self.derived_index.get(name) {
            return match cmp {
                None => Ok(Atom::Derived(d)),
                Some(_) => Err(AtomError(format!(
                    "derived atom `{name}` is a proposition and takes no comparison"
                ))),
            };
        }
        let Some(var) = self.var_id(name) else {
            return Err(AtomError(format!(
                "unknown atom `{name}`: not a variable, derived atom or step field (prim, ctl, arg, stepped)"
            )));
        };
        let v = self.var(var);
        match (&v.ty, cmp) {
            (VarType::Bool, None) => Ok(Atom::Bool { var, value: true }),
            (VarType::Bool, Some((op, lit))) => {
                let negate = neg_of(op, name)?;
                let b = match lit {
                    Literal::Ident(s) if s == "true" => true,
                    Literal::Ident(s) if s == "false" => false,
                    _ => {
                        return Err(AtomError(format!(
                            "boolean `{name}` is compared with true or false, found `{lit}`"
                        )));
                    }
                };
                Ok(Atom::Bool {
                    var,
                    value: b != negate,
                })
            }
            (VarType::Enum { values }, Some((op, lit))) => {
                let negate = neg_of(op, name)?;
                let s = ident(lit, name)?;
                let value = v.value_index(&s).ok_or_else(|| {
                    AtomError(format!(
                        "`{s}` is not a value of `{name}`; expected one of {}",
                        values.join(", ")
                    ))
                })?;
                Ok(Atom::EnumIs { var, value, negate })
            }
            (VarType::Enum { values }, None) => Err(AtomError(format!(
                "`{name}` is an enumeration; compare it, e.g. `{name} == {}`",
                values.first().map_or("VALUE", String::as_str)
            ))),
            (VarType::Number { unit, bands, .. }, Some((op, lit))) => match lit {
                Literal::Number { value, unit: u } => {
                    let value = finite(name, *value)?;
                    if let Some(u) = u
                        && u != unit
                    {
                        return Err(AtomError(format!(
                            "`{name}` is in {unit}, not {}{}",
                            escape(u),
                            exponent_hint(value, u)
                        )));
                    }
                    Ok(Atom::NumCmp {
                        var,
                        op,
                        rhs: value,
                    })
                }
                Literal::Ident(s) if is_non_finite_name(s) => Err(not_finite(name, op, s)),
                Literal::Ident(s) if !matches!(op, CmpOp::Eq | CmpOp::Ne) => {
                    Err(AtomError(format!(
                        "`{name}` {} `{}`: a numeric variable is compared with a number by {}, or with one of its bands by == or != (bands: {})",
                        op.symbol(),
                        escape(s),
                        op.symbol(),
                        self.list(bands.iter().map(|b| b.name.as_str()))
                    )))
                }
                Literal::Ident(s) => {
                    let negate = neg_of(op, name)?;
                    let (i, b) = bands
                        .iter()
                        .enumerate()
                        .find(|(_, b)| &b.name == s)
                        .ok_or_else(|| {
                            AtomError(format!(
                                "`{s}` is not a band of `{name}`; bands: {}",
                                self.list(bands.iter().map(|b| b.name.as_str()))
                            ))
                        })?;
                    Ok(Atom::InBand {
                        var,
                        band: i as u16,
                        lo: b.min,
                        hi: b.max,
                        negate,
                    })
                }
            },
            (VarType::Number { .. }, None) => Err(AtomError(format!(
                "`{name}` is numeric; compare it, e.g. `{name} <= 10`"
            ))),
        }
    }

    /// The units a step's number can carry: `s` (waits) and every knob's
    /// set-point unit.
    fn arg_units(&self) -> Vec<String> {
        let mut out = vec!["s".to_string()];
        for c in &self.controls {
            if let Some(u) = &c.unit
                && !out.contains(u)
            {
                out.push(u.clone());
            }
        }
        out
    }

    fn list<'a>(&self, it: impl Iterator<Item = &'a str>) -> String {
        listing(&it.collect::<Vec<&str>>())
    }

    /// Abs: abstract a raw snapshot into the initial symbolic state s0.
    ///
    /// Returns the state and every ambiguity (variables that became
    /// `Unknown`, and why). Malformed snapshots (unknown names, wrong types,
    /// values a variable cannot take, confidence outside [0, 1]) are errors.
    pub fn abstract_snapshot(
        &self,
        z: &Snapshot,
    ) -> Result<(Vec<Value>, Vec<Ambiguity>), SnapshotErrors> {
        let mut errs = Vec::new();
        if let Some(p) = &z.panel
            && p != &self.name
        {
            errs.push(format!(
                "snapshot is of panel `{}`, not `{}`",
                escape(p),
                self.name
            ));
        }
        // Every key must name a variable observed from that section.
        let expect = |section: &str, raw: &str, errs: &mut Vec<String>| match self.var_id(raw) {
            None => {
                let key = escape(raw);
                errs.push(format!("{section}.{key}: unknown variable `{key}`"))
            }
            Some(id) => {
                let key = raw;
                let want = match self.var(id).observe {
                    Observe::Reading => "readings",
                    Observe::Bit => "bits",
                    Observe::State => "states",
                    Observe::WordBit { .. } => "words",
                    Observe::None { .. } => "",
                };
                if want.is_empty() {
                    errs.push(format!(
                        "{section}.{key}: `{key}` is not observable (the model tracks it)"
                    ));
                } else if want != section {
                    errs.push(format!(
                        "{section}.{key}: `{key}` is observed in `{want}`, not `{section}`"
                    ));
                }
            }
        };
        for k in z.readings.keys() {
            expect("readings", k, &mut errs);
        }
        for k in z.bits.keys() {
            expect("bits", k, &mut errs);
        }
        for k in z.states.keys() {
            expect("states", k, &mut errs);
        }
        for k in z.words.keys() {
            if !self
                .vars
                .iter()
                .any(|v| matches!(&v.observe, Observe::WordBit { word, .. } if word == k))
            {
                let k = escape(k);
                errs.push(format!(
                    "words.{k}: no variable of this panel is read from a word `{k}`"
                ));
            }
        }
        let threshold = self.confidence_threshold;
        let mut state = Vec::with_capacity(self.vars.len());
        let mut amb = Vec::new();
        let conf_ok =
            |name: &str, c: Option<f64>, errs: &mut Vec<String>| -> Result<(), AmbiguityReason> {
                match c {
                    Some(c) if !(0.0..=1.0).contains(&c) => {
                        errs.push(format!("`{name}`: confidence {c} outside [0, 1]"));
                        Ok(())
                    }
                    Some(c) if c < threshold => Err(AmbiguityReason::LowConfidence {
                        confidence: c,
                        threshold,
                    }),
                    _ => Ok(()),
                }
            };
        for v in &self.vars {
            let name = v.name.as_str();
            let r: Result<Value, AmbiguityReason> = match &v.observe {
                Observe::None { initial } => Ok(*initial),
                Observe::Bit => match z.bits.get(name).map(|o| o.parts()) {
                    None => Err(AmbiguityReason::Missing),
                    Some((None, _)) => Err(AmbiguityReason::Unreadable),
                    Some((Some(b), c)) => conf_ok(name, c, &mut errs).map(|_| Value::Bool(*b)),
                },
                Observe::WordBit { word, bit } => match z.words.get(word).map(|o| o.parts()) {
                    None => Err(AmbiguityReason::Missing),
                    Some((None, _)) => Err(AmbiguityReason::Unreadable),
                    Some((Some(w), c)) => {
                        conf_ok(name, c, &mut errs).map(|_| Value::Bool((w >> bit) & 1 == 1))
                    }
                },
                Observe::State => match z.states.get(name).map(|o| o.parts()) {
                    None => Err(AmbiguityReason::Missing),
                    Some((None, _)) => Err(AmbiguityReason::Unreadable),
                    Some((Some(s), c)) => match v.value_index(s) {
                        Some(i) => conf_ok(name, c, &mut errs).map(|_| Value::Enum(i)),
                        None => {
                            let values = match &v.ty {
                                VarType::Enum { values } => values.join(", "),
                                _ => String::new(),
                            };
                            errs.push(format!("states.{name}: `{}` is not a value of `{name}`; expected one of {values}", escape(s)));
                            Ok(Value::Unknown)
                        }
                    },
                },
                Observe::Reading => match z.readings.get(name).map(|o| o.parts()) {
                    None => Err(AmbiguityReason::Missing),
                    Some((None, _)) => Err(AmbiguityReason::Unreadable),
                    Some((Some(&x), c)) => {
                        if !x.is_finite() {
                            errs.push(format!("readings.{name}: value is not finite"));
                            Ok(Value::Unknown)
                        } else {
                            conf_ok(name, c, &mut errs).and_then(|_| match &v.ty {
                                VarType::Number {
                                    min,
                                    max,
                                    bands,
                                    tolerance,
                                    ..
                                } => {
                                    let outside = x < *min
                                        || x > *max
                                        || (!bands.is_empty()
                                            && !bands.iter().any(|b| x >= b.min && x <= b.max));
                                    if outside {
                                        Err(AmbiguityReason::OutsideBands { value: x })
                                    } else {
                                        Ok(Value::Num {
                                            lo: (x - tolerance).max(*min),
                                            hi: (x + tolerance).min(*max),
                                        })
                                    }
                                }
                                _ => Ok(Value::Unknown),
                            })
                        }
                    }
                },
            };
            match r {
                Ok(val) => state.push(val),
                Err(reason) => {
                    amb.push(Ambiguity {
                        variable: v.name.clone(),
                        reason,
                    });
                    state.push(Value::Unknown);
                }
            }
        }
        if errs.is_empty() {
            Ok((state, amb))
        } else {
            Err(SnapshotErrors(errs))
        }
    }

    /// Resolve every step of a plan against the model; all errors together.
    /// A plan of more than [`crate::MAX_PLAN_STEPS`] steps is one error,
    /// [`StepError::PlanTooLong`], at the first step beyond the limit.
    pub fn resolve_plan(&self, plan: &Plan) -> Result<Vec<ResolvedStep>, PlanErrors> {
        if let Some(beyond) = plan.steps.get(crate::MAX_PLAN_STEPS) {
            return Err(PlanErrors(vec![PlanError {
                index: crate::MAX_PLAN_STEPS + 1,
                step: beyond.to_string(),
                error: StepError::PlanTooLong {
                    steps: plan.steps.len(),
                },
            }]));
        }
        let mut out = Vec::with_capacity(plan.steps.len());
        let mut errs = Vec::new();
        for (i, step) in plan.steps.iter().enumerate() {
            match self.resolve_step(step) {
                Ok(r) => out.push(r),
                Err(error) => errs.push(PlanError {
                    index: i + 1,
                    step: step.to_string(),
                    error,
                }),
            }
        }
        if errs.is_empty() {
            Ok(out)
        } else {
            Err(PlanErrors(errs))
        }
    }

    /// Resolve one step: its control, parameter and the action that gives it
    /// semantics. A step the model has no action for is an error.
    ///
    /// A step whose number the model cannot take (a non-finite set-point, a
    /// wait that is negative or not finite, [`Step::check_values`]) is an
    /// error here, wherever the step came from.
    ///
    /// A value the step's argument would put into a state must lie in the
    /// receiving variable's domain (its declared range, its enumeration
    /// values): a set-point outside it is an error here, never a state.
    pub fn resolve_step(&self, step: &Step) -> Result<ResolvedStep, StepError> {
        let rs = self.resolve_shape(step)?;
        self.check_arg_domain(rs.action, rs.facts.arg, step)?;
        Ok(rs)
    }

    /// [`Model::resolve_step`] without the argument's domain check.
    fn resolve_shape(&self, step: &Step) -> Result<ResolvedStep, StepError> {
        step.check_values().map_err(StepError::Value)?;
        let kind = step.primitive();
        let control = match step.control() {
            None => None,
            Some(c) => {
                let id = self
                    .control_id(c)
                    .ok_or_else(|| StepError::UnknownControl {
                        control: c.to_string(),
                        primitive: kind,
                        fitting: self
                            .controls
                            .iter()
                            .filter(|k| k.kind.primitives().contains(&kind))
                            .map(|k| k.id.clone())
                            .collect(),
                    })?;
                let ctl = self.control(id);
                if !ctl.kind.primitives().contains(&kind) {
                    return Err(StepError::WrongControl {
                        primitive: kind,
                        control: c.to_string(),
                        kind: ctl.kind.name(),
                        takes: ctl.kind.primitives().iter().map(|p| p.name()).collect(),
                    });
                }
                Some(id)
            }
        };
        let arg = match step.arg() {
            None => StepArg::None,
            Some(ArgRef::Number(x)) => StepArg::Num(x),
            Some(ArgRef::Name(s)) => match self.symbol_id(s) {
                Some(sym) => StepArg::Sym(sym),
                None => return Err(self.bad_arg(step, control, s)),
            },
        };
        if let (Step::SetPoint { unit, .. }, Some(c)) = (step, control)
            && let Some(want) = &self.control(c).unit
            && unit != want
        {
            return Err(StepError::Unit {
                unit: unit.clone(),
                want: want.clone(),
            });
        }
        if let (Step::Selector { position: p, .. } | Step::ModeSwitch { mode: p, .. }, Some(c)) =
            (step, control)
            && !self.control(c).positions.iter().any(|q| q == p)
        {
            return Err(self.bad_arg(step, control, p));
        }
        let sym = match arg {
            StepArg::Sym(s) => Some(s),
            _ => None,
        };
        let action = sym
            .and_then(|s| self.action_index.get(&(kind, control, Some(s))))
            .or_else(|| self.action_index.get(&(kind, control, None)))
            .copied()
            .ok_or_else(|| StepError::NoEffect {
                step: step.to_string(),
            })?;
        Ok(ResolvedStep {
            step: step.clone(),
            facts: StepFacts { kind, control, arg },
            action,
        })
    }

    /// The declared range a numeric step argument must lie in: the
    /// intersection of the ranges of every numeric variable some case of
    /// `step`'s action assigns the argument to (`None` when the step
    /// assigns its number to nothing, or does not resolve).
    pub fn arg_range(&self, step: &Step) -> Option<(f64, f64)> {
        let rs = self.resolve_shape(step).ok()?;
        let mut out: Option<(f64, f64)> = None;
        for case in &self.actions[rs.action.index()].cases {
            for (var, eff) in &case.set {
                if let (Effect::Arg, VarType::Number { min, max, .. }) = (eff, &self.var(*var).ty) {
                    let (lo, hi) = out.unwrap_or((f64::NEG_INFINITY, f64::INFINITY));
                    out = Some((lo.max(*min), hi.min(*max)));
                }
            }
        }
        out
    }

    /// Every value a step's argument puts into a state lies in the domain
    /// of the variable that receives it: a number in the variable's declared
    /// range, a name among its enumeration values. Checked against every
    /// case of the action that assigns the argument (whichever applies in a
    /// given state), so a value outside a domain is an error here, never a
    /// state.
    fn check_arg_domain(
        &self,
        action: ActionId,
        arg: StepArg,
        step: &Step,
    ) -> Result<(), StepError> {
        for case in &self.actions[action.index()].cases {
            for (var, eff) in &case.set {
                if *eff != Effect::Arg {
                    continue;
                }
                let v = self.var(*var);
                match (&v.ty, arg) {
                    (VarType::Number { unit, min, max, .. }, StepArg::Num(x)) => {
                        if !(*min..=*max).contains(&x) {
                            return Err(StepError::OutOfRange {
                                step: step.to_string(),
                                value: x,
                                unit: unit.clone(),
                                min: *min,
                                max: *max,
                                variable: v.name.clone(),
                            });
                        }
                    }
                    (VarType::Enum { values }, StepArg::Sym(sym)) => {
                        let name = self.symbol(sym);
                        if !values.iter().any(|x| x == name) {
                            return Err(StepError::NotAValue {
                                step: step.to_string(),
                                value: name.to_string(),
                                variable: v.name.clone(),
                                values: values.clone(),
                            });
                        }
                    }
                    (ty, a) => {
                        let what = match a {
                            StepArg::Num(_) => "a number",
                            StepArg::Sym(_) => "a name",
                            StepArg::None => "no argument",
                        };
                        let want = match ty {
                            VarType::Bool => "a boolean",
                            VarType::Enum { .. } => "one of its values",
                            VarType::Number { .. } => "a number",
                        };
                        return Err(StepError::ArgType {
                            step: step.to_string(),
                            given: what,
                            variable: v.name.clone(),
                            wants: want,
                        });
                    }
                }
            }
        }
        Ok(())
    }

    fn bad_arg(&self, step: &Step, control: Option<ControlId>, s: &str) -> StepError {
        let kind = step.primitive();
        let options: Vec<String> = match (kind, control) {
            (PrimitiveKind::Selector | PrimitiveKind::ModeSwitch, Some(c)) => {
                self.control(c).positions.clone()
            }
            (PrimitiveKind::SafetyCheck, c) => self
                .actions
                .iter()
                .filter(|a| a.primitive == kind && a.control == c)
                .filter_map(|a| a.arg.map(|s| self.symbol(s).to_string()))
                .collect(),
            (PrimitiveKind::ControlTrigger, Some(c)) => match self.control(c).kind {
                ControlKind::Toggle => vec!["toggle".into()],
                _ => vec!["press".into(), "release".into()],
            },
            _ => vec![],
        };
        let what = match kind {
            PrimitiveKind::SafetyCheck => "condition",
            PrimitiveKind::ModeSwitch => "mode",
            PrimitiveKind::ControlTrigger => "action",
            _ => "position",
        };
        StepError::BadArgument {
            arg: s.to_string(),
            what,
            options,
        }
    }

    /// Trans: the symbolic state after applying `step` in `state`.
    ///
    /// The first case whose guard is true applies. A guard that is unknown
    /// (it reads an ambiguous variable) forks: the result is the join of the
    /// case applied and the remaining cases, so every variable the outcomes
    /// disagree on becomes `Unknown` (numeric intervals take their hull).
    pub fn trans(&self, state: &[Value], step: &ResolvedStep) -> Vec<Value> {
        let mut out = state.to_vec();
        self.trans_into(state, step, &mut out);
        out
    }

    /// [`Model::trans`] writing into `out` (same length as `state`).
    pub fn trans_into(&self, state: &[Value], step: &ResolvedStep, out: &mut [Value]) {
        let action = self.action(step.action);
        out.copy_from_slice(state);
        self.apply_cases(state, step, &action.cases, out);
    }

    fn apply_cases(&self, state: &[Value], step: &ResolvedStep, cases: &[Case], out: &mut [Value]) {
        for (i, case) in cases.iter().enumerate() {
            let g = match &case.when {
                None => Tri::True,
                Some(p) => p.eval(state, Some(&step.facts), &self.derived),
            };
            match g {
                Tri::False => continue,
                Tri::True => {
                    self.assign(case, step, out);
                    return;
                }
                Tri::Unknown => {
                    let mut taken = state.to_vec();
                    self.assign(case, step, &mut taken);
                    let mut rest = state.to_vec();
                    self.apply_cases(state, step, &cases[i + 1..], &mut rest);
                    for ((o, a), b) in out.iter_mut().zip(taken).zip(rest) {
                        *o = a.join(b);
                    }
                    return;
                }
            }
        }
    }

    fn assign(&self, case: &Case, step: &ResolvedStep, out: &mut [Value]) {
        for (var, eff) in &case.set {
            out[var.index()] = match eff {
                Effect::Const(v) => *v,
                Effect::Arg => match step.facts.arg {
                    StepArg::Num(x) => Value::num(x),
                    StepArg::Sym(s) => self
                        .var(*var)
                        .value_index(self.symbol(s))
                        .map_or(Value::Unknown, Value::Enum),
                    StepArg::None => Value::Unknown,
                },
            };
        }
    }

    /// Build the run R = ⟨s0, η1, s1, …, ηT, sT⟩ of `plan` from `s0`.
    pub fn simulate(&self, s0: &[Value], plan: &Plan) -> Result<Run, PlanErrors> {
        let steps = self.resolve_plan(plan)?;
        Ok(self.simulate_resolved(s0, steps))
    }

    /// Build the run of already resolved steps.
    pub fn simulate_resolved(&self, s0: &[Value], steps: Vec<ResolvedStep>) -> Run {
        let n = self.vars.len();
        let mut values = Vec::with_capacity(n * (steps.len() + 1));
        values.extend_from_slice(&s0[..n.min(s0.len())]);
        values.resize(n, Value::Unknown);
        for (i, step) in steps.iter().enumerate() {
            let start = values.len();
            values.extend_from_within(i * n..(i + 1) * n);
            let (prev, next) = values.split_at_mut(start);
            self.trans_into(&prev[i * n..], step, next);
        }
        Run::new(n, values, steps)
    }

    /// Evaluate a proposition in state `i` of a run (Λ for propositions).
    pub fn eval_in_run(&self, p: &Prop, run: &Run, i: usize) -> Tri {
        p.eval(run.state(i), run.facts(i), &self.derived)
    }

    /// Every step this model gives semantics to: each selector and toggle
    /// position (as `selector` and `mode_switch`), button press and release,
    /// toggle flip, safety check and observation, plus a `set_point` on each
    /// knob and a `wait` for each of `numbers` (set-points only within the
    /// range of the variable the knob sets, waits only for `n >= 0`).
    /// Deterministic order; every returned step resolves.
    pub fn step_catalog(&self, numbers: &[f64]) -> Vec<Step> {
        use crate::plan::TriggerAction;
        let mut out = Vec::new();
        for c in &self.controls {
            let id = c.id.clone();
            match c.kind {
                ControlKind::Selector | ControlKind::Toggle => {
                    for p in &c.positions {
                        out.push(Step::Selector {
                            control: id.clone(),
                            position: p.clone(),
                        });
                        out.push(Step::ModeSwitch {
                            control: id.clone(),
                            mode: p.clone(),
                        });
                    }
                    out.push(Step::ControlTrigger {
                        control: id.clone(),
                        action: TriggerAction::Toggle,
                    });
                }
                ControlKind::Button => {
                    out.push(Step::ControlTrigger {
                        control: id.clone(),
                        action: TriggerAction::Press,
                    });
                    out.push(Step::ControlTrigger {
                        control: id.clone(),
                        action: TriggerAction::Release,
                    });
                }
                ControlKind::Knob => {
                    let cid = self.control_id(&c.id);
                    let range = self
                        .actions
                        .iter()
                        .filter(|a| a.control == cid && a.primitive == PrimitiveKind::SetPoint)
                        .flat_map(|a| a.cases.iter().flat_map(|k| k.set.iter()))
                        .find(|(_, e)| *e == Effect::Arg)
                        .and_then(|(v, _)| match &self.var(*v).ty {
                            VarType::Number { min, max, .. } => Some((*min, *max)),
                            _ => None,
                        });
                    for &x in numbers {
                        if range.is_none_or(|(lo, hi)| x >= lo && x <= hi) && x.is_finite() {
                            out.push(Step::SetPoint {
                                control: id.clone(),
                                value: x,
                                unit: c.unit.clone().unwrap_or_default(),
                            });
                        }
                    }
                }
                ControlKind::Indicator | ControlKind::Display => {
                    out.push(Step::Observe {
                        control: id.clone(),
                    });
                    for a in &self.actions {
                        if a.primitive == PrimitiveKind::SafetyCheck
                            && a.control.map(|x| self.control(x).id.as_str()) == Some(c.id.as_str())
                            && let Some(arg) = a.arg
                        {
                            out.push(Step::SafetyCheck {
                                control: id.clone(),
                                condition: self.symbol(arg).to_string(),
                            });
                        }
                    }
                }
            }
        }
        for &x in numbers {
            if x.is_finite() && x >= 0.0 {
                out.push(Step::Wait { seconds: x });
            }
        }
        out.retain(|s| self.resolve_step(s).is_ok());
        out.dedup();
        out
    }

    /// The numeric constants the model's guards compare step arguments with
    /// (`arg >= 10` in a wait guard gives 10), sorted and deduplicated.
    pub fn arg_constants(&self) -> Vec<f64> {
        fn walk(p: &Prop, derived: &[Prop], out: &mut Vec<f64>) {
            match p {
                Prop::Atom(Atom::ArgNum { rhs, .. }) => out.push(*rhs),
                Prop::Atom(Atom::Derived(d)) => {
                    if let Some(q) = derived.get(d.index()) {
                        walk(q, derived, out)
                    }
                }
                Prop::Not(q) => walk(q, derived, out),
                Prop::And(qs) | Prop::Or(qs) => qs.iter().for_each(|q| walk(q, derived, out)),
                _ => {}
            }
        }
        let mut out = Vec::new();
        for a in &self.actions {
            for c in &a.cases {
                if let Some(w) = &c.when {
                    walk(w, &self.derived, &mut out);
                }
            }
        }
        out.sort_by(f64::total_cmp);
        out.dedup();
        out
    }

    /// What a perfect reader sees of `state` on the panel: every
    /// *observable* variable with a known value, read bare (full
    /// confidence); a number as its interval's lower end (its value, for an
    /// exact state). Memory variables the panel does not show and unknown
    /// values are left out. Abs of the result gives back the observable
    /// part of an exact state; a device that follows the model (a dry run,
    /// a test double) reports this.
    pub fn shown_snapshot(&self, state: &[Value]) -> Snapshot {
        use crate::state::Observation;
        let mut z = Snapshot::default();
        for (v, &x) in self.vars.iter().zip(state) {
            if matches!(v.observe, Observe::None { .. }) {
                continue;
            }
            match (&v.ty, x) {
                (VarType::Bool, Value::Bool(b)) => {
                    z.bits.insert(v.name.clone(), Observation::Bare(Some(b)));
                }
                (VarType::Enum { values }, Value::Enum(i)) => {
                    if let Some(name) = values.get(usize::from(i)) {
                        z.states
                            .insert(v.name.clone(), Observation::Bare(Some(name.clone())));
                    }
                }
                (VarType::Number { .. }, Value::Num { lo, .. }) => {
                    z.readings
                        .insert(v.name.clone(), Observation::Bare(Some(lo)));
                }
                _ => {}
            }
        }
        z
    }

    /// `name = value` pairs of a state, for display.
    pub fn show_state(&self, state: &[Value]) -> Vec<(String, String)> {
        self.vars
            .iter()
            .zip(state)
            .map(|(v, &x)| (v.name.clone(), v.show(x)))
            .collect()
    }
}

impl fmt::Display for ResolvedStep {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        self.step.fmt(f)
    }
}
