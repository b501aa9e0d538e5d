//! The `[layout]` section of a panel spec: where the panel and each of its
//! controls are in the robot's workspace, and how each control is operated.
//!
//! The format is documented on the crate ([`crate`], "The `[layout]`
//! section"). [`Layout::from_panel`] reads the section through
//! [`Panel::reserved_section`], validates it against the panel's model and
//! reports every finding together, each located by file, line and column.

use std::collections::BTreeMap;
use std::ops::Range;

use nalgebra::{Matrix3, Rotation3, Vector3};
use panelshield_ir::{
    Action, ControlId, ControlKind, Diagnostic, Diagnostics, Effect, Model, Panel, PrimitiveKind,
    Role, SourceFile, Value, VarId, VarType,
};
use serde::Deserialize;
use toml::Spanned;
use toml::de::{DeValue, ValueDeserializer};

use crate::model::{ArmModel, Joints};
use crate::pose::{Pose, Tcp, pose_from_parts, pose_from_vector};

/// Default approach (and retreat) distance along the normal, metres.
pub const DEFAULT_APPROACH: f64 = 0.05;
/// Default camera distance from an indicator or display, metres.
pub const DEFAULT_VIEW_DISTANCE: f64 = 0.10;
/// Default uncertainty (degrees) tolerated in the current angle of an
/// absolute knob (see [`KnobGeometry::Absolute`]).
pub const DEFAULT_KNOB_TOLERANCE_DEG: f64 = 2.0;
/// Two controls closer than this in the panel plane (metres) are a layout
/// error (overlapping controls, or a unit mistake).
pub const MIN_CONTROL_SPACING: f64 = 0.01;

/// Where the current position of a selector or toggle is read from: the
/// variable its actions set, and the value of that variable at each of the
/// control's positions (by position index).
#[derive(Clone, Debug, PartialEq)]
pub struct PositionSource {
    variable: VarId,
    name: String,
    values: Vec<Value>,
}

impl PositionSource {
    /// The variable.
    pub fn variable(&self) -> VarId {
        self.variable
    }

    /// The variable's name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The index of the control's position in a symbolic state, `None`
    /// when the variable is unknown (or holds a value that is no position).
    pub fn current(&self, state: &[Value]) -> Option<usize> {
        let v = state.get(self.variable.index())?;
        if v.is_unknown() {
            return None;
        }
        self.values.iter().position(|x| x == v)
    }
}

/// How a knob's set-point maps to a motion.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum KnobGeometry {
    /// An absolute knob: the set-point `v` is at angle `zero + v·per_unit`.
    /// The turn goes from the angle of the current value (the variable the
    /// knob's set-point action sets, from the symbolic state) to that of the
    /// new value.
    Absolute {
        /// Angle at value 0, radians.
        zero: f64,
        /// Radians per unit of the set-point.
        per_unit: f64,
        /// Largest uncertainty of the current angle accepted, radians: an
        /// interval value of the variable is used by its midpoint when its
        /// width times `|per_unit|` is at most this.
        tolerance: f64,
        /// The variable the set-point goes to.
        variable: VarId,
        /// Its name.
        name: String,
        /// Its range: the ends of the knob's scale.
        min: f64,
        /// Upper end.
        max: f64,
    },
    /// A value-independent gesture: grip, turn by `turn` radians, let go (an
    /// incremental dial whose entered value is confirmed on the
    /// controller's display; the value itself is not modelled kinematically).
    Turn {
        /// The turn, radians.
        turn: f64,
    },
}

/// How a control is operated.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum Geometry {
    /// A push button.
    Button {
        /// Press depth along the normal, metres.
        press: f64,
        /// Maintained: `press` holds the button down until its `release`
        /// step (a jog button).
        hold: bool,
        /// Latching: `press` latches it down, `release` grips the latched
        /// head at the press depth and twists it by this angle (radians,
        /// counter-clockwise seen facing the panel) to release it (a
        /// mushroom emergency stop).
        twist: Option<f64>,
    },
    /// A rotary selector: the angle of each named position (radians,
    /// counter-clockwise seen facing the panel), by position index.
    Selector {
        /// Angles by position index.
        angles: Vec<f64>,
        /// Where its current position is read from.
        source: PositionSource,
    },
    /// A two-position lever.
    Toggle {
        /// Unit direction (panel frame, in the control's plane) in which the
        /// lever moves from the first position to the second.
        throw: Vector3<f64>,
        /// Distance the lever's push point moves between the positions,
        /// metres.
        travel: f64,
        /// Where its current position is read from (needed for a
        /// `control_trigger toggle`; `mode_switch` needs none).
        source: Option<PositionSource>,
    },
    /// A set-point knob.
    Knob(KnobGeometry),
    /// An indicator or display, read by the camera.
    View {
        /// Camera position relative to the control, in the control's frame
        /// (z along the normal), metres.
        offset: Vector3<f64>,
    },
}

/// The layout of one control.
#[derive(Clone, Debug, PartialEq)]
pub struct ControlLayout {
    id: String,
    control: ControlId,
    kind: ControlKind,
    positions: Vec<String>,
    at: Vector3<f64>,
    normal: Vector3<f64>,
    approach: f64,
    geometry: Geometry,
}

impl ControlLayout {
    /// The control's id.
    pub fn id(&self) -> &str {
        &self.id
    }

    /// The control in the panel's model.
    pub fn control(&self) -> ControlId {
        self.control
    }

    /// Its kind.
    pub fn kind(&self) -> ControlKind {
        self.kind
    }

    /// Its named positions (selectors, toggles).
    pub fn positions(&self) -> &[String] {
        &self.positions
    }

    /// The contact point in the panel frame, metres (z: height of the
    /// contact surface above the panel plane).
    pub fn at(&self) -> &Vector3<f64> {
        &self.at
    }

    /// Unit outward surface normal in the panel frame.
    pub fn normal(&self) -> &Vector3<f64> {
        &self.normal
    }

    /// Approach and retreat distance along the normal, metres.
    pub fn approach(&self) -> f64 {
        self.approach
    }

    /// How it is operated.
    pub fn geometry(&self) -> &Geometry {
        &self.geometry
    }

    /// The rotation of the control's frame in the panel frame: z along the
    /// normal, x the panel's x projected onto the control's plane.
    fn rotation_in_panel(&self) -> Matrix3<f64> {
        let z = self.normal;
        let ex = Vector3::x();
        let mut x = ex - z * ex.dot(&z);
        if x.norm() < 1e-6 {
            let ey = Vector3::y();
            x = ey - z * ey.dot(&z);
        }
        let x = x.normalize();
        let y = z.cross(&x);
        Matrix3::from_columns(&[x, y, z])
    }
}

/// A validated panel layout.
#[derive(Clone, Debug)]
pub struct Layout {
    panel_name: String,
    panel_pose: Pose,
    tcp: Tcp,
    tcp_vector: [f64; 6],
    camera: Pose,
    home: Joints,
    tool_roll: f64,
    view_distance: f64,
    controls: Vec<ControlLayout>,
    by_control: Vec<Option<usize>>,
    top: f64,
}

impl Layout {
    /// Read and validate the `[layout]` section of a loaded panel spec.
    /// Every finding is reported, located in the spec file.
    pub fn from_panel(panel: &Panel) -> Result<Layout, Diagnostics> {
        let src = panel.source();
        let mut d = Diags {
            src,
            list: Vec::new(),
        };
        let layout = read(&mut d, panel);
        match layout {
            Some(l) if d.list.is_empty() => Ok(l),
            _ => {
                if d.list.is_empty() {
                    d.err(0..0, "the `[layout]` section could not be read");
                }
                d.list.sort_by_key(|x| (x.span.start, x.span.end));
                Err(Diagnostics(d.list))
            }
        }
    }

    /// The panel the layout was validated against.
    pub fn panel_name(&self) -> &str {
        &self.panel_name
    }

    /// The panel frame in the robot's base frame (DH frame 0).
    pub fn panel_pose(&self) -> &Pose {
        &self.panel_pose
    }

    /// Move the panel (e.g. to study another mounting position).
    pub fn with_panel_pose(mut self, pose: Pose) -> Layout {
        self.panel_pose = pose;
        self
    }

    /// The tool centre point in the flange frame.
    pub fn tcp(&self) -> &Tcp {
        &self.tcp
    }

    /// The tool centre point as UR's six-vector (for `set_tcp`).
    pub fn tcp_vector(&self) -> [f64; 6] {
        self.tcp_vector
    }

    /// The camera's pose in the flange frame (z: viewing direction).
    pub fn camera(&self) -> &Pose {
        &self.camera
    }

    /// The joint configuration a plan starts from and returns to, radians.
    pub fn home(&self) -> &Joints {
        &self.home
    }

    /// The default camera distance for indicators and displays, metres.
    pub fn view_distance(&self) -> f64 {
        self.view_distance
    }

    /// Every control entry, in file order.
    pub fn controls(&self) -> &[ControlLayout] {
        &self.controls
    }

    /// The entry of a control of the model, if it has one.
    pub fn control(&self, id: ControlId) -> Option<&ControlLayout> {
        self.by_control
            .get(id.index())
            .copied()
            .flatten()
            .map(|i| &self.controls[i])
    }

    /// The entry of a control by its id.
    pub fn control_by_name(&self, name: &str) -> Option<&ControlLayout> {
        self.controls.iter().find(|c| c.id == name)
    }

    /// Height (panel z, metres) of the highest contact surface: the free
    /// motion between steps keeps the tool above it (see
    /// [`crate::ReachLimits::free_clearance`]).
    pub fn top(&self) -> f64 {
        self.top
    }

    /// The control's frame in the robot's base frame: origin at the contact
    /// point, z along the outward normal.
    pub fn control_frame(&self, c: &ControlLayout) -> Pose {
        self.panel_pose * pose_from_parts(c.at, c.rotation_in_panel())
    }

    /// A point given in the panel frame, in the base frame.
    pub fn panel_point(&self, p: &Vector3<f64>) -> Vector3<f64> {
        (self.panel_pose * nalgebra::Point3::from(*p)).coords
    }

    /// The TCP pose with the tool at `point` (panel frame), pointing into
    /// the panel along the control's normal, turned by `roll` radians about
    /// the tool axis from the neutral grasp (`tool_roll`). A knob or
    /// selector at angle θ (counter-clockwise seen facing the panel) is
    /// gripped with `roll = −θ`.
    pub fn tool_pose(&self, c: &ControlLayout, point: &Vector3<f64>, roll: f64) -> Pose {
        let r = self.tool_rotation(c, roll);
        pose_from_parts(self.panel_point(point), r)
    }

    fn tool_rotation(&self, c: &ControlLayout, roll: f64) -> Matrix3<f64> {
        let r_bc = self.panel_pose.rotation.matrix() * c.rotation_in_panel();
        // Rx(π): the tool's z is the control's −z.
        let flip = Matrix3::from_diagonal(&Vector3::new(1.0, -1.0, -1.0));
        let spin = Rotation3::from_axis_angle(&Vector3::z_axis(), self.tool_roll + roll);
        r_bc * flip * spin.matrix()
    }

    /// The TCP pose that puts the camera at `offset` (control frame) from
    /// the control, looking at it.
    pub fn view_pose(&self, c: &ControlLayout, offset: &Vector3<f64>) -> Pose {
        let r_pc = c.rotation_in_panel();
        let cam_panel = c.at + r_pc * offset;
        let cam = self.panel_point(&cam_panel);
        let target = self.panel_point(&c.at);
        let z = (target - cam).normalize();
        let neutral = self.tool_rotation(c, 0.0);
        let mut x = neutral.column(0).into_owned();
        x -= z * x.dot(&z);
        if x.norm() < 1e-6 {
            x = neutral.column(1).into_owned();
            x -= z * x.dot(&z);
        }
        let x = x.normalize();
        let y = z.cross(&x);
        let cam_pose = pose_from_parts(cam, Matrix3::from_columns(&[x, y, z]));
        let flange = cam_pose * self.camera.inverse();
        self.tcp.apply(&flange)
    }
}

/// Collects located diagnostics of one file.
struct Diags<'s> {
    src: &'s SourceFile,
    list: Vec<Diagnostic>,
}

impl Diags<'_> {
    fn err(&mut self, span: Range<usize>, msg: impl Into<String>) {
        let d = self.src.diag(span, msg);
        self.list.push(d);
    }
}

fn de<T: for<'de> Deserialize<'de>>(
    d: &mut Diags<'_>,
    v: &Spanned<DeValue<'_>>,
    what: &str,
) -> Option<T> {
    match T::deserialize(ValueDeserializer::from(v.clone())) {
        Ok(t) => Some(t),
        Err(e) => {
            let span = e.span().unwrap_or(v.span());
            d.err(span, format!("in {what}: {}", e.message().trim_end()));
            None
        }
    }
}

/// One control entry as written.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawControl {
    at: Spanned<Vec<f64>>,
    normal: Option<Spanned<Vec<f64>>>,
    approach: Option<Spanned<f64>>,
    press: Option<Spanned<f64>>,
    hold: Option<Spanned<bool>>,
    twist: Option<Spanned<f64>>,
    angles: Option<Spanned<BTreeMap<Spanned<String>, Spanned<f64>>>>,
    throw: Option<Spanned<Vec<f64>>>,
    travel: Option<Spanned<f64>>,
    per_unit: Option<Spanned<f64>>,
    zero: Option<Spanned<f64>>,
    tolerance: Option<Spanned<f64>>,
    turn: Option<Spanned<f64>>,
    view: Option<Spanned<Vec<f64>>>,
}

const KEYS: &[&str] = &[
    "panel",
    "tcp",
    "camera",
    "home",
    "approach",
    "view_distance",
    "tool_roll",
    "controls",
];

/// A number within `[lo, hi]` (finite), else a diagnostic.
fn check_range(d: &mut Diags<'_>, v: &Spanned<f64>, lo: f64, hi: f64, what: &str) -> Option<f64> {
    let x = *v.get_ref();
    if x.is_finite() && x >= lo && x <= hi {
        Some(x)
    } else {
        d.err(v.span(), format!("{what} = {x} is outside [{lo}, {hi}]"));
        None
    }
}

/// A vector of exactly `n` finite numbers.
fn check_len(d: &mut Diags<'_>, v: &Spanned<Vec<f64>>, n: usize, what: &str) -> Option<Vec<f64>> {
    let xs = v.get_ref();
    if xs.len() != n {
        d.err(
            v.span(),
            format!("{what} needs {n} numbers, got {}", xs.len()),
        );
        return None;
    }
    if let Some(x) = xs.iter().find(|x| !x.is_finite()) {
        d.err(v.span(), format!("{what} has a non-finite entry ({x})"));
        return None;
    }
    Some(xs.clone())
}

fn read(d: &mut Diags<'_>, panel: &Panel) -> Option<Layout> {
    let model = &panel.model;
    let text = panel.source().text();
    let layout = match panel.required_section(
        "layout",
        "the robot needs the panel's pose and where each control is",
    ) {
        Ok(layout) => layout,
        Err(e) => {
            d.list.push(e);
            return None;
        }
    };
    let t = layout.table();
    let header = layout.span();
    let mut panel_pose = None;
    let mut tcp = Some(([0.0; 6], Tcp::identity()));
    let mut camera: Option<Option<Pose>> = Some(None);
    let mut home = None;
    let mut approach = Some(DEFAULT_APPROACH);
    let mut view_distance = Some(DEFAULT_VIEW_DISTANCE);
    let mut tool_roll = Some(0.0);
    let mut controls_value = None;
    for (k, v) in t.iter() {
        match k.get_ref().as_ref() {
            "panel" => {
                panel_pose = de::<Spanned<Vec<f64>>>(d, v, "`layout.panel`")
                    .and_then(|x| check_len(d, &x, 6, "`layout.panel` (x, y, z, rx, ry, rz)"))
                    .and_then(|x| {
                        let far = x[..3].iter().any(|c| c.abs() > 2.0);
                        if far {
                            d.err(
                                v.span(),
                                "`layout.panel` puts the panel more than 2 m from the robot base (the position is in metres)",
                            );
                            None
                        } else {
                            Some(pose_from_vector(&[x[0], x[1], x[2], x[3], x[4], x[5]]))
                        }
                    });
            }
            "tcp" => {
                tcp = de::<Spanned<Vec<f64>>>(d, v, "`layout.tcp`")
                    .and_then(|x| check_len(d, &x, 6, "`layout.tcp` (x, y, z, rx, ry, rz)"))
                    .and_then(|x| {
                        let on_axis = x[0] == 0.0 && x[1] == 0.0 && x[3] == 0.0 && x[4] == 0.0;
                        if !on_axis {
                            d.err(
                                v.span(),
                                "`layout.tcp` must lie on the flange axis (x = y = 0) with its z along the flange's (rx = ry = 0): selector and knob turns are wrist-3 rotations about the tool axis",
                            );
                            return None;
                        }
                        if !(0.0..=0.4).contains(&x[2]) {
                            d.err(
                                v.span(),
                                format!("`layout.tcp` z = {} m is outside [0, 0.4] m", x[2]),
                            );
                            return None;
                        }
                        let vec = [x[0], x[1], x[2], x[3], x[4], x[5]];
                        Tcp::from_vector(&vec).ok().map(|t| (vec, t))
                    });
            }
            "camera" => {
                camera = de::<Spanned<Vec<f64>>>(d, v, "`layout.camera`")
                    .and_then(|x| check_len(d, &x, 6, "`layout.camera` (x, y, z, rx, ry, rz)"))
                    .and_then(|x| {
                        if x[..3].iter().map(|c| c * c).sum::<f64>().sqrt() > 0.4 {
                            d.err(
                                v.span(),
                                "`layout.camera` is more than 0.4 m from the flange (the position is in metres)",
                            );
                            return None;
                        }
                        Some(Some(pose_from_vector(&[x[0], x[1], x[2], x[3], x[4], x[5]])))
                    });
            }
            "home" => {
                home = de::<Spanned<Vec<f64>>>(d, v, "`layout.home`")
                    .and_then(|x| check_len(d, &x, 6, "`layout.home` (six joint angles, degrees)"))
                    .and_then(|x| {
                        let q: Joints = std::array::from_fn(|j| x[j].to_radians());
                        let limits = ArmModel::Ur3.limits();
                        if let Some(j) =
                            (0..6).find(|&j| !(limits.lower[j] <= q[j] && q[j] <= limits.upper[j]))
                        {
                            d.err(
                                v.span(),
                                format!(
                                    "`layout.home` joint {} = {}° is outside its limits [{}°, {}°]",
                                    j + 1,
                                    x[j],
                                    limits.lower[j].to_degrees(),
                                    limits.upper[j].to_degrees()
                                ),
                            );
                            None
                        } else {
                            Some(q)
                        }
                    });
            }
            "approach" => {
                approach = de::<Spanned<f64>>(d, v, "`layout.approach`")
                    .and_then(|x| check_range(d, &x, 0.005, 0.3, "`layout.approach` (m)"));
            }
            "view_distance" => {
                view_distance = de::<Spanned<f64>>(d, v, "`layout.view_distance`")
                    .and_then(|x| check_range(d, &x, 0.02, 0.5, "`layout.view_distance` (m)"));
            }
            "tool_roll" => {
                tool_roll = de::<Spanned<f64>>(d, v, "`layout.tool_roll`")
                    .and_then(|x| check_range(d, &x, -360.0, 360.0, "`layout.tool_roll` (degrees)"))
                    .map(f64::to_radians);
            }
            "controls" => controls_value = Some((k.span(), v)),
            other => d.err(
                k.span(),
                format!(
                    "unknown key `layout.{other}`; expected one of {}",
                    KEYS.join(", ")
                ),
            ),
        }
    }
    for (key, missing) in [
        ("panel", t.get("panel").is_none()),
        ("home", t.get("home").is_none()),
    ] {
        if missing {
            let what = if key == "panel" {
                "the panel frame's pose in the robot base frame, [x, y, z, rx, ry, rz]"
            } else {
                "the home joint configuration in degrees"
            };
            d.err(header.clone(), format!("`[layout]` lacks `{key}`: {what}"));
        }
    }
    let approach_default = approach.unwrap_or(DEFAULT_APPROACH);
    let view_default = view_distance.unwrap_or(DEFAULT_VIEW_DISTANCE);
    let mut controls = Vec::new();
    let mut entry_span: Vec<Option<Range<usize>>> = vec![None; model.controls().len()];
    // The `[layout.controls]` table as the parser located it (a text
    // search would be fooled by spacing or by the header inside a string).
    let controls_span = controls_value
        .as_ref()
        .map_or(header.clone(), |(_, v)| v.span());
    match controls_value {
        None => d.err(
            header.clone(),
            "`[layout]` lacks `controls`: a `[layout.controls]` table with an entry per control",
        ),
        Some((_, v)) => match v.get_ref() {
            DeValue::Table(ct) => {
                for (k, e) in ct.iter() {
                    let name = k.get_ref().as_ref();
                    let Some(cid) = model.control_id(name) else {
                        let ids: Vec<&str> =
                            model.controls().iter().map(|c| c.id.as_str()).collect();
                        d.err(
                            k.span(),
                            format!("unknown control `{name}`; the panel has {}", ids.join(", ")),
                        );
                        continue;
                    };
                    entry_span[cid.index()] = Some(k.span());
                    let what = format!("`layout.controls.{name}`");
                    let before = d.list.len();
                    let Some(raw) = de::<RawControl>(d, e, &what) else {
                        hint_angles(text, &mut d.list[before..]);
                        continue;
                    };
                    if let Some(c) = control(
                        d,
                        model,
                        cid,
                        &raw,
                        e.span(),
                        approach_default,
                        view_default,
                    ) {
                        controls.push(c);
                    }
                }
            }
            _ => d.err(
                v.span(),
                "`layout.controls` must be a table (`[layout.controls]`) of one entry per control",
            ),
        },
    }
    // Every control a step can act on or read needs an entry.
    let mut by_control = vec![None; model.controls().len()];
    for (i, c) in controls.iter().enumerate() {
        by_control[c.control.index()] = Some(i);
    }
    if controls_value.is_some() {
        let mut missing = Vec::new();
        for (i, c) in model.controls().iter().enumerate() {
            let cid = ControlId::from_index(i);
            let acted = model.actions().iter().any(|a| a.control == Some(cid));
            if acted && entry_span[i].is_none() {
                missing.push(c.id.as_str());
            }
        }
        if !missing.is_empty() {
            d.err(
                controls_span.clone(),
                format!(
                    "`[layout.controls]` has no entry for {} (every control a plan step can act on or read needs one)",
                    missing
                        .iter()
                        .map(|m| format!("`{m}`"))
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
            );
        }
    }
    // Controls on top of each other (or a unit mistake).
    for i in 0..controls.len() {
        for j in 0..i {
            let (a, b) = (&controls[i], &controls[j]);
            let gap = ((a.at.x - b.at.x).powi(2) + (a.at.y - b.at.y).powi(2)).sqrt();
            if gap < MIN_CONTROL_SPACING {
                let span = entry_span[a.control.index()]
                    .clone()
                    .unwrap_or(controls_span.clone());
                d.err(
                    span,
                    format!(
                        "`{}` is {:.4} m from `{}` in the panel plane (controls must be at least {} m apart; positions are in metres)",
                        a.id, gap, b.id, MIN_CONTROL_SPACING
                    ),
                );
            }
        }
    }
    let top = controls.iter().map(|c| c.at.z).fold(0.0, f64::max);
    let (tcp_vector, tcp) = tcp?;
    let camera = camera?.unwrap_or(*tcp.offset());
    Some(Layout {
        panel_name: model.name().to_string(),
        panel_pose: panel_pose?,
        tcp,
        tcp_vector,
        camera,
        home: home?,
        tool_roll: tool_roll?,
        view_distance: view_distance?,
        controls,
        by_control,
        top,
    })
}

/// A selector's `angles` written as something other than a table: say what
/// the table looks like.
fn hint_angles(text: &str, found: &mut [Diagnostic]) {
    for f in found {
        let before = text.get(..f.span.start).unwrap_or("").trim_end();
        if before.ends_with("angles =") {
            f.message.push_str(
                " (`angles` is a table of each position's angle in degrees: `angles = { POSITION = degrees, … }`)",
            );
        }
    }
}

/// The actions of a control.
fn actions_of(model: &Model, cid: ControlId) -> impl Iterator<Item = &Action> {
    model
        .actions()
        .iter()
        .filter(move |a| a.control == Some(cid))
}

/// Where the current position of a selector or toggle is read from.
///
/// An enumeration variable that the control's `selector`/`mode_switch`
/// actions set and whose values include every position (by name); if
/// several, the one set from the step's argument (`"$arg"`). Failing that,
/// for two positions, a boolean variable that the action for each position
/// sets to one constant, different for the two.
pub fn position_source(model: &Model, cid: ControlId) -> Option<PositionSource> {
    let ctl = model.control(cid);
    let turning = |a: &&Action| {
        matches!(
            a.primitive,
            PrimitiveKind::Selector | PrimitiveKind::ModeSwitch
        )
    };
    let mut cands: Vec<(VarId, bool)> = Vec::new();
    for a in actions_of(model, cid).filter(turning) {
        for case in &a.cases {
            for (v, e) in &case.set {
                let VarType::Enum { values } = &model.var(*v).ty else {
                    continue;
                };
                if !ctl.positions.iter().all(|p| values.contains(p)) {
                    continue;
                }
                let by_arg = matches!(e, Effect::Arg);
                match cands.iter_mut().find(|(x, _)| x == v) {
                    Some(c) => c.1 |= by_arg,
                    None => cands.push((*v, by_arg)),
                }
            }
        }
    }
    let pick = if cands.len() == 1 {
        Some(cands[0].0)
    } else {
        let by_arg: Vec<VarId> = cands.iter().filter(|c| c.1).map(|c| c.0).collect();
        (by_arg.len() == 1).then(|| by_arg[0])
    };
    if let Some(v) = pick {
        let var = model.var(v);
        let values = ctl
            .positions
            .iter()
            .map(|p| var.value_index(p).map_or(Value::Unknown, Value::Enum))
            .collect();
        return Some(PositionSource {
            variable: v,
            name: var.name.clone(),
            values,
        });
    }
    if ctl.positions.len() != 2 {
        return None;
    }
    let mut found = Vec::new();
    for (i, var) in model.vars().iter().enumerate() {
        if var.ty != VarType::Bool {
            continue;
        }
        let v = VarId::from_index(i);
        let mut sets: [Vec<bool>; 2] = [Vec::new(), Vec::new()];
        for a in actions_of(model, cid).filter(turning) {
            let Some(arg) = a.arg else { continue };
            let Some(p) = ctl.positions.iter().position(|p| p == model.symbol(arg)) else {
                continue;
            };
            for case in &a.cases {
                for (w, e) in &case.set {
                    if *w == v
                        && let Effect::Const(Value::Bool(b)) = e
                    {
                        sets[p].push(*b);
                    }
                }
            }
        }
        let one = |s: &[bool]| -> Option<bool> {
            let first = *s.first()?;
            s.iter().all(|&b| b == first).then_some(first)
        };
        if let (Some(b0), Some(b1)) = (one(&sets[0]), one(&sets[1]))
            && b0 != b1
        {
            found.push((v, [b0, b1]));
        }
    }
    if let [(v, [b0, b1])] = found[..] {
        return Some(PositionSource {
            variable: v,
            name: model.var(v).name.clone(),
            values: vec![Value::Bool(b0), Value::Bool(b1)],
        });
    }
    None
}

/// The numeric variable a knob's set-point action assigns from the step's
/// value, with its range and role.
fn knob_variable(model: &Model, cid: ControlId) -> Option<(VarId, f64, f64, Role)> {
    let mut found: Vec<VarId> = Vec::new();
    for a in actions_of(model, cid).filter(|a| a.primitive == PrimitiveKind::SetPoint) {
        for case in &a.cases {
            for (v, e) in &case.set {
                if matches!(e, Effect::Arg) && !found.contains(v) {
                    found.push(*v);
                }
            }
        }
    }
    let [v] = found[..] else { return None };
    let var = model.var(v);
    match &var.ty {
        VarType::Number { min, max, .. } => Some((v, *min, *max, var.role)),
        _ => None,
    }
}

/// A kind-specific key: its name, where it was written, the kinds it
/// applies to and their names for the message.
type KeyRule<'a> = (&'a str, Option<Range<usize>>, &'a [ControlKind], &'a str);

/// Validate one control entry against its control.
#[allow(clippy::too_many_arguments)]
fn control(
    d: &mut Diags<'_>,
    model: &Model,
    cid: ControlId,
    raw: &RawControl,
    span: Range<usize>,
    approach_default: f64,
    view_default: f64,
) -> Option<ControlLayout> {
    let ctl = model.control(cid);
    let kind = ctl.kind;
    let name = ctl.id.as_str();
    let errors_before = d.list.len();
    // Keys that apply to some kinds only.
    let is = |ks: &[ControlKind]| ks.contains(&kind);
    use ControlKind as K;
    let keyed: [KeyRule<'_>; 12] = [
        (
            "approach",
            raw.approach.as_ref().map(|x| x.span()),
            &[K::Button, K::Selector, K::Toggle, K::Knob],
            "buttons, selectors, toggles and knobs",
        ),
        (
            "press",
            raw.press.as_ref().map(|x| x.span()),
            &[K::Button],
            "buttons",
        ),
        (
            "hold",
            raw.hold.as_ref().map(|x| x.span()),
            &[K::Button],
            "buttons",
        ),
        (
            "twist",
            raw.twist.as_ref().map(|x| x.span()),
            &[K::Button],
            "buttons",
        ),
        (
            "angles",
            raw.angles.as_ref().map(|x| x.span()),
            &[K::Selector],
            "selectors",
        ),
        (
            "throw",
            raw.throw.as_ref().map(|x| x.span()),
            &[K::Toggle],
            "toggles",
        ),
        (
            "travel",
            raw.travel.as_ref().map(|x| x.span()),
            &[K::Toggle],
            "toggles",
        ),
        (
            "per_unit",
            raw.per_unit.as_ref().map(|x| x.span()),
            &[K::Knob],
            "knobs",
        ),
        (
            "zero",
            raw.zero.as_ref().map(|x| x.span()),
            &[K::Knob],
            "knobs",
        ),
        (
            "tolerance",
            raw.tolerance.as_ref().map(|x| x.span()),
            &[K::Knob],
            "knobs",
        ),
        (
            "turn",
            raw.turn.as_ref().map(|x| x.span()),
            &[K::Knob],
            "knobs",
        ),
        (
            "view",
            raw.view.as_ref().map(|x| x.span()),
            &[K::Indicator, K::Display],
            "indicators and displays",
        ),
    ];
    for (key, sp, kinds, which) in keyed {
        if let Some(sp) = sp
            && !is(kinds)
        {
            d.err(
                sp,
                format!("`{key}` applies to {which}; `{name}` is a {}", kind.name()),
            );
        }
    }
    // Position and normal.
    let at = check_len(d, &raw.at, 3, &format!("`{name}.at` (x, y, z in the panel frame, m)"))
        .and_then(|x| {
            if x[0].abs() > 2.0 || x[1].abs() > 2.0 {
                d.err(
                    raw.at.span(),
                    format!("`{name}.at` is more than 2 m from the panel origin (positions are in metres)"),
                );
                None
            } else if !(-0.05..=0.2).contains(&x[2]) {
                d.err(
                    raw.at.span(),
                    format!("`{name}.at` z = {} m (height of the contact surface above the panel) is outside [-0.05, 0.2] m", x[2]),
                );
                None
            } else {
                Some(Vector3::new(x[0], x[1], x[2]))
            }
        });
    let normal = match &raw.normal {
        None => Some(Vector3::z()),
        Some(n) => check_len(d, n, 3, &format!("`{name}.normal`")).and_then(|x| {
            let v = Vector3::new(x[0], x[1], x[2]);
            let len = v.norm();
            if (len - 1.0).abs() > 1e-3 {
                d.err(n.span(), format!("`{name}.normal` must be a unit vector (its length is {len:.6})"));
                None
            } else if v.z < 0.1 {
                d.err(
                    n.span(),
                    format!("`{name}.normal` must point out of the panel, toward the robot (its z is {:.3})", v.z),
                );
                None
            } else {
                Some(v / len)
            }
        }),
    };
    let approach = match &raw.approach {
        None => Some(approach_default),
        Some(a) => check_range(d, a, 0.005, 0.3, &format!("`{name}.approach` (m)")),
    };
    let deg = |d: &mut Diags<'_>, v: &Spanned<f64>, lo: f64, hi: f64, what: &str| {
        check_range(d, v, lo, hi, what).map(f64::to_radians)
    };
    let geometry = match kind {
        K::Button => {
            let press = match &raw.press {
                Some(p) => check_range(d, p, 0.0005, 0.05, &format!("`{name}.press` (press depth, m)")),
                None => {
                    d.err(span.clone(), format!("button `{name}` needs `press` (its press depth, m)"));
                    None
                }
            };
            let hold = raw.hold.as_ref().is_some_and(|h| *h.get_ref());
            let twist = match &raw.twist {
                None => Some(None),
                Some(t) => match deg(d, t, -180.0, 180.0, &format!("`{name}.twist` (degrees)")) {
                    Some(a) if a.abs() < 1f64.to_radians() => {
                        d.err(t.span(), format!("`{name}.twist` must be at least 1° either way"));
                        None
                    }
                    other => other.map(Some),
                },
            };
            if hold
                && let (Some(h), Some(_)) = (&raw.hold, &raw.twist)
            {
                d.err(
                    h.span(),
                    format!("`{name}`: a held button (`hold`) cannot also latch (`twist`)"),
                );
            }
            match (press, twist) {
                (Some(press), Some(twist)) => Some(Geometry::Button { press, hold, twist }),
                _ => None,
            }
        }
        K::Selector => {
            let source = position_source(model, cid);
            if source.is_none() {
                d.err(
                    span.clone(),
                    format!(
                        "cannot tell the current position of selector `{name}` from the model: no enumeration variable its actions set has all of its positions ({}) as values",
                        ctl.positions.join(", ")
                    ),
                );
            }
            let angles = match &raw.angles {
                None => {
                    d.err(
                        span.clone(),
                        format!(
                            "selector `{name}` needs `angles = {{ {} }}` (degrees)",
                            ctl.positions.iter().map(|p| format!("{p} = …")).collect::<Vec<_>>().join(", ")
                        ),
                    );
                    None
                }
                Some(a) => selector_angles(d, name, &ctl.positions, a),
            };
            match (angles, source) {
                (Some(angles), Some(source)) => Some(Geometry::Selector { angles, source }),
                _ => None,
            }
        }
        K::Toggle => {
            if ctl.positions.len() != 2 {
                d.err(
                    span.clone(),
                    format!("toggle `{name}` has {} positions; a toggle's layout needs exactly two", ctl.positions.len()),
                );
            }
            let throw = match &raw.throw {
                None => {
                    d.err(
                        span.clone(),
                        format!(
                            "toggle `{name}` needs `throw = [dx, dy]` (the direction from {} to {} in the panel plane)",
                            ctl.positions.first().map_or("?", String::as_str),
                            ctl.positions.get(1).map_or("?", String::as_str)
                        ),
                    );
                    None
                }
                Some(t) => check_len(d, t, 2, &format!("`{name}.throw` (dx, dy in the panel plane)")).and_then(|x| {
                    let v = Vector3::new(x[0], x[1], 0.0);
                    let len = v.norm();
                    if (len - 1.0).abs() > 1e-3 {
                        d.err(t.span(), format!("`{name}.throw` must be a unit vector (its length is {len:.6})"));
                        None
                    } else {
                        Some(v / len)
                    }
                }),
            };
            let travel = match &raw.travel {
                None => {
                    d.err(span.clone(), format!("toggle `{name}` needs `travel` (how far the lever's push point moves, m)"));
                    None
                }
                Some(t) => check_range(d, t, 0.002, 0.1, &format!("`{name}.travel` (m)")),
            };
            let has_flip = actions_of(model, cid).any(|a| a.primitive == PrimitiveKind::ControlTrigger);
            let source = position_source(model, cid);
            if has_flip && source.is_none() {
                d.err(
                    span.clone(),
                    format!("cannot tell the current position of toggle `{name}` from the model, which a `control_trigger` flip needs: no variable its `mode_switch` actions set tells its positions apart"),
                );
            }
            match (throw, travel, normal) {
                (Some(throw), Some(travel), Some(n)) => {
                    // Keep the throw in the control's plane.
                    let t = throw - n * throw.dot(&n);
                    if t.norm() < 0.5 {
                        d.err(span.clone(), format!("`{name}.throw` is nearly along the control's normal"));
                        None
                    } else {
                        Some(Geometry::Toggle { throw: t.normalize(), travel, source })
                    }
                }
                _ => None,
            }
        }
        K::Knob => knob(d, model, cid, name, raw, &span),
        K::Indicator | K::Display => match &raw.view {
            None => Some(Geometry::View { offset: Vector3::new(0.0, 0.0, view_default) }),
            Some(v) => check_len(d, v, 3, &format!("`{name}.view` (camera offset x, y, z in the control frame, m)")).and_then(|x| {
                let off = Vector3::new(x[0], x[1], x[2]);
                if off.z < 0.02 || off.norm() > 0.5 {
                    d.err(
                        v.span(),
                        format!("`{name}.view` must put the camera 0.02 m or more in front of the control and within 0.5 m of it"),
                    );
                    None
                } else {
                    Some(Geometry::View { offset: off })
                }
            }),
        },
    };
    if d.list.len() > errors_before {
        return None;
    }
    Some(ControlLayout {
        id: ctl.id.clone(),
        control: cid,
        kind,
        positions: ctl.positions.clone(),
        at: at?,
        normal: normal?,
        approach: approach?,
        geometry: geometry?,
    })
}

/// A selector's `angles` table: exactly its positions, degrees in
/// [−180, 180], pairwise at least 1° apart. Radians by position index.
fn selector_angles(
    d: &mut Diags<'_>,
    name: &str,
    positions: &[String],
    angles: &Spanned<BTreeMap<Spanned<String>, Spanned<f64>>>,
) -> Option<Vec<f64>> {
    let before = d.list.len();
    let mut out = vec![f64::NAN; positions.len()];
    for (k, v) in angles.get_ref() {
        match positions.iter().position(|p| p == k.get_ref()) {
            None => d.err(
                k.span(),
                format!(
                    "`{}` is not a position of selector `{name}` (its positions: {})",
                    k.get_ref(),
                    positions.join(", ")
                ),
            ),
            Some(i) => {
                if let Some(a) = check_range(
                    d,
                    v,
                    -180.0,
                    180.0,
                    &format!("`{name}.angles.{}` (degrees)", k.get_ref()),
                ) {
                    out[i] = a;
                }
            }
        }
    }
    let missing: Vec<&str> = positions
        .iter()
        .filter(|p| !angles.get_ref().keys().any(|k| k.get_ref() == *p))
        .map(String::as_str)
        .collect();
    if !missing.is_empty() {
        d.err(
            angles.span(),
            format!(
                "`{name}.angles` lacks position(s) {} (every position of the selector needs its angle)",
                missing.join(", ")
            ),
        );
    }
    if d.list.len() > before {
        return None;
    }
    for i in 0..out.len() {
        for j in 0..i {
            if (out[i] - out[j]).abs() < 1.0 {
                d.err(
                    angles.span(),
                    format!(
                        "`{name}.angles`: positions {} and {} are less than 1° apart",
                        positions[j], positions[i]
                    ),
                );
                return None;
            }
        }
    }
    Some(out.into_iter().map(f64::to_radians).collect())
}

fn knob(
    d: &mut Diags<'_>,
    model: &Model,
    cid: ControlId,
    name: &str,
    raw: &RawControl,
    span: &Range<usize>,
) -> Option<Geometry> {
    match (&raw.per_unit, &raw.turn) {
        (Some(_), Some(t)) => {
            d.err(
                t.span(),
                format!("knob `{name}`: give either `per_unit` (an absolute knob) or `turn` (a fixed gesture), not both"),
            );
            None
        }
        (None, None) => {
            d.err(
                span.clone(),
                format!("knob `{name}` needs `per_unit` (degrees per unit: an absolute knob) or `turn` (degrees: a fixed gesture)"),
            );
            None
        }
        (None, Some(t)) => {
            for (key, sp) in [
                ("zero", raw.zero.as_ref().map(|x| x.span())),
                ("tolerance", raw.tolerance.as_ref().map(|x| x.span())),
            ] {
                if let Some(sp) = sp {
                    d.err(sp, format!("`{key}` applies to absolute knobs (`per_unit`), not to the fixed turn of `{name}`"));
                }
            }
            let turn = check_range(d, t, -360.0, 360.0, &format!("`{name}.turn` (degrees)"))?;
            if turn.abs() < 1.0 {
                d.err(
                    t.span(),
                    format!("`{name}.turn` must be at least 1° (it is {turn}°)"),
                );
                return None;
            }
            Some(Geometry::Knob(KnobGeometry::Turn {
                turn: turn.to_radians(),
            }))
        }
        (Some(p), None) => {
            let Some((var, min, max, role)) = knob_variable(model, cid) else {
                d.err(
                    p.span(),
                    format!("absolute knob `{name}`: no single numeric variable is set from its set-point, so its current angle is unknown; use `turn`"),
                );
                return None;
            };
            let vname = model.var(var).name.clone();
            if role != Role::Setpoint {
                d.err(
                    p.span(),
                    format!(
                        "absolute knob `{name}`: its set-point goes to `{vname}`, a {} variable, which does not tell where the knob stands; use `turn`",
                        match role {
                            Role::Reading => "reading",
                            _ => "non-setpoint",
                        }
                    ),
                );
                return None;
            }
            let per_unit = *p.get_ref();
            if !per_unit.is_finite() || per_unit == 0.0 {
                d.err(
                    p.span(),
                    format!("`{name}.per_unit` must be a non-zero number of degrees per unit"),
                );
                return None;
            }
            let zero = match &raw.zero {
                None => 0.0,
                Some(z) => check_range(d, z, -360.0, 360.0, &format!("`{name}.zero` (degrees)"))?,
            };
            let tolerance = match &raw.tolerance {
                None => DEFAULT_KNOB_TOLERANCE_DEG,
                Some(t) => check_range(d, t, 0.0, 45.0, &format!("`{name}.tolerance` (degrees)"))?,
            };
            let ends = [zero + min * per_unit, zero + max * per_unit];
            if ends.iter().any(|a| a.abs() > 360.0) {
                d.err(
                    p.span(),
                    format!(
                        "knob `{name}`: `{vname}` spans [{min}, {max}], which puts the scale at [{:.1}°, {:.1}°]; the knob's angles must stay within ±360°",
                        ends[0], ends[1]
                    ),
                );
                return None;
            }
            Some(Geometry::Knob(KnobGeometry::Absolute {
                zero: zero.to_radians(),
                per_unit: per_unit.to_radians(),
                tolerance: tolerance.to_radians(),
                variable: var,
                name: vname,
                min,
                max,
            }))
        }
    }
}
