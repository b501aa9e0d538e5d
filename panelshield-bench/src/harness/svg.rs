//! Hand-written SVG bar charts: no dependency, valid XML, labelled axes.

use std::fmt::Write;

/// One series of a grouped bar chart: a value per group (`None`: no bar).
#[derive(Clone, Debug, PartialEq)]
pub struct Series {
    /// Legend text.
    pub name: String,
    /// One value per group, in the axis unit.
    pub values: Vec<Option<f64>>,
}

/// A bar chart: groups along x, one bar per series in each group.
#[derive(Clone, Debug, PartialEq)]
pub struct Chart {
    /// Title (first line at the top).
    pub title: String,
    /// Subtitle (second line), e.g. the planner and seed.
    pub subtitle: String,
    /// The x axis label.
    pub x_label: String,
    /// The y axis label.
    pub y_label: String,
    /// Group names along x.
    pub groups: Vec<String>,
    /// The series.
    pub series: Vec<Series>,
    /// Top of the y axis (values above are clipped to it).
    pub y_max: f64,
    /// Suffix of value labels (`%`).
    pub unit: String,
    /// Slant the group names (long names, one bar per group).
    pub slant_labels: bool,
}

const PALETTE: [&str; 8] = [
    "#4e79a7", "#f28e2b", "#e15759", "#59a14f", "#76b7b2", "#edc948", "#b07aa1", "#9c755f",
];

/// Escape text for XML character data and attribute values.
pub fn escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            c if (c as u32) < 0x20 && c != '\n' && c != '\t' => {}
            c => out.push(c),
        }
    }
    out
}

/// A "nice" tick step for an axis from 0 to `max` with about five ticks.
fn tick_step(max: f64) -> f64 {
    let raw = (max / 5.0).max(f64::MIN_POSITIVE);
    let mag = 10f64.powf(raw.log10().floor());
    let norm = raw / mag;
    let nice = if norm <= 1.0 {
        1.0
    } else if norm <= 2.0 {
        2.0
    } else if norm <= 2.5 {
        2.5
    } else if norm <= 5.0 {
        5.0
    } else {
        10.0
    };
    nice * mag
}

impl Chart {
    /// Render the chart as a standalone SVG document.
    pub fn render(&self) -> String {
        let y_max = if self.y_max.is_finite() && self.y_max > 0.0 {
            self.y_max
        } else {
            1.0
        };
        let ns = self.series.len().max(1);
        let ng = self.groups.len().max(1);
        let bar_w = 22.0;
        let gap = 28.0;
        let group_w = ns as f64 * bar_w + gap;
        let bottom = if self.slant_labels { 150.0 } else { 70.0 };
        let (left, right, top) = (70.0, 220.0, 70.0);
        let plot_w = (ng as f64 * group_w).max(420.0);
        let group_w = plot_w / ng as f64;
        let plot_h = 300.0;
        let width = left + plot_w + right;
        let height = top + plot_h + bottom;
        let y = |v: f64| top + plot_h - (v.clamp(0.0, y_max) / y_max) * plot_h;
        let mut s = String::new();
        let _ = writeln!(s, r#"<?xml version="1.0" encoding="UTF-8"?>"#);
        let _ = writeln!(
            s,
            r#"<svg xmlns="http://www.w3.org/2000/svg" width="{width:.0}" height="{height:.0}" viewBox="0 0 {width:.0} {height:.0}" font-family="Helvetica, Arial, sans-serif" font-size="12">"#
        );
        let _ = writeln!(s, r#"<title>{}</title>"#, escape(&self.title));
        let _ = writeln!(
            s,
            r#"<rect x="0" y="0" width="{width:.0}" height="{height:.0}" fill="white"/>"#
        );
        let _ = writeln!(
            s,
            r#"<text x="{:.1}" y="24" font-size="16" font-weight="bold">{}</text>"#,
            left,
            escape(&self.title)
        );
        let _ = writeln!(
            s,
            r#"<text x="{:.1}" y="44" fill="dimgray">{}</text>"#,
            left,
            escape(&self.subtitle)
        );
        // Grid and y ticks.
        let step = tick_step(y_max);
        let mut t = 0.0;
        while t <= y_max + step * 1e-9 {
            let yy = y(t);
            let _ = writeln!(
                s,
                r#"<line x1="{left:.1}" y1="{yy:.1}" x2="{:.1}" y2="{yy:.1}" stroke="gainsboro"/><text x="{:.1}" y="{:.1}" text-anchor="end">{}{}</text>"#,
                left + plot_w,
                left - 6.0,
                yy + 4.0,
                fmt_num(t),
                escape(&self.unit)
            );
            t += step;
        }
        // Axes.
        let _ = writeln!(
            s,
            r#"<line x1="{left:.1}" y1="{top:.1}" x2="{left:.1}" y2="{:.1}" stroke="black"/><line x1="{left:.1}" y1="{:.1}" x2="{:.1}" y2="{:.1}" stroke="black"/>"#,
            top + plot_h,
            top + plot_h,
            left + plot_w,
            top + plot_h
        );
        // Bars.
        for (g, name) in self.groups.iter().enumerate() {
            let gx = left + (group_w - ns as f64 * bar_w) / 2.0 + g as f64 * group_w;
            for (k, ser) in self.series.iter().enumerate() {
                let Some(Some(v)) = ser.values.get(g) else {
                    continue;
                };
                let x = gx + k as f64 * bar_w;
                let yy = y(*v);
                let h = top + plot_h - yy;
                let _ = writeln!(
                    s,
                    r#"<rect x="{x:.1}" y="{yy:.1}" width="{:.1}" height="{h:.1}" fill="{}"><title>{}: {} {}{}</title></rect>"#,
                    bar_w - 2.0,
                    PALETTE[k % PALETTE.len()],
                    escape(&ser.name),
                    escape(name),
                    fmt_num(*v),
                    escape(&self.unit)
                );
                let _ = writeln!(
                    s,
                    r#"<text x="{:.1}" y="{:.1}" font-size="9" text-anchor="middle">{}</text>"#,
                    x + (bar_w - 2.0) / 2.0,
                    yy - 3.0,
                    fmt_num(*v)
                );
            }
            let cx = gx + (ns as f64 * bar_w) / 2.0;
            let cy = top + plot_h + 18.0;
            if self.slant_labels {
                let _ = writeln!(
                    s,
                    r#"<text x="{cx:.1}" y="{cy:.1}" text-anchor="end" transform="rotate(-35 {cx:.1} {cy:.1})">{}</text>"#,
                    escape(name)
                );
            } else {
                let _ = writeln!(
                    s,
                    r#"<text x="{cx:.1}" y="{cy:.1}" text-anchor="middle">{}</text>"#,
                    escape(name)
                );
            }
        }
        // Axis labels.
        let _ = writeln!(
            s,
            r#"<text x="{:.1}" y="{:.1}" text-anchor="middle" font-weight="bold">{}</text>"#,
            left + plot_w / 2.0,
            top + plot_h + bottom - 22.0,
            escape(&self.x_label)
        );
        let _ = writeln!(
            s,
            r#"<text x="18" y="{:.1}" text-anchor="middle" font-weight="bold" transform="rotate(-90 18 {:.1})">{}</text>"#,
            top + plot_h / 2.0,
            top + plot_h / 2.0,
            escape(&self.y_label)
        );
        // Legend.
        let lx = left + plot_w + 20.0;
        for (k, ser) in self.series.iter().enumerate() {
            let ly = top + 10.0 + k as f64 * 20.0;
            let _ = writeln!(
                s,
                r#"<rect x="{lx:.1}" y="{:.1}" width="12" height="12" fill="{}"/><text x="{:.1}" y="{ly:.1}">{}</text>"#,
                ly - 10.0,
                PALETTE[k % PALETTE.len()],
                lx + 18.0,
                escape(&ser.name)
            );
        }
        s.push_str("</svg>\n");
        s
    }
}

fn fmt_num(v: f64) -> String {
    if (v - v.round()).abs() < 1e-9 {
        format!("{v:.0}")
    } else {
        format!("{v:.1}")
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// A small XML well-formedness check: balanced tags, quoted attributes,
    /// known entities only, one root. Enough for the charts we write.
    pub(crate) fn well_formed(xml: &str) -> Result<(), String> {
        let body = xml
            .strip_prefix(r#"<?xml version="1.0" encoding="UTF-8"?>"#)
            .ok_or("no XML declaration")?;
        let mut stack: Vec<String> = Vec::new();
        let mut roots = 0;
        let mut rest = body;
        while let Some(i) = rest.find(['<', '&']) {
            let (text, tail) = rest.split_at(i);
            if !stack.is_empty() || text.trim().is_empty() {
            } else {
                return Err(format!("text outside the root: {text:?}"));
            }
            if tail.starts_with('&') {
                let end = tail.find(';').ok_or("unterminated entity")?;
                let ent = &tail[1..end];
                if !["amp", "lt", "gt", "quot", "apos"].contains(&ent) {
                    return Err(format!("unknown entity &{ent};"));
                }
                rest = &tail[end + 1..];
                continue;
            }
            let end = tail.find('>').ok_or("unterminated tag")?;
            let tag = &tail[1..end];
            if tag.contains('<') {
                return Err(format!("`<` inside a tag: {tag}"));
            }
            if tag.matches('"').count() % 2 != 0 {
                return Err(format!("unbalanced quotes in <{tag}>"));
            }
            if let Some(name) = tag.strip_prefix('/') {
                let open = stack
                    .pop()
                    .ok_or_else(|| format!("closing </{name}> without an open tag"))?;
                if open != name.trim() {
                    return Err(format!("<{open}> closed by </{name}>"));
                }
            } else {
                let name: String = tag
                    .chars()
                    .take_while(|c| !c.is_whitespace() && *c != '/')
                    .collect();
                if stack.is_empty() {
                    roots += 1;
                }
                if !tag.ends_with('/') {
                    stack.push(name);
                }
            }
            rest = &tail[end + 1..];
        }
        if !stack.is_empty() {
            return Err(format!("unclosed tags: {stack:?}"));
        }
        if roots != 1 {
            return Err(format!("{roots} root elements"));
        }
        Ok(())
    }

    #[test]
    fn charts_are_well_formed_and_labelled() {
        let c = Chart {
            title: "Success <rate> & more".into(),
            subtitle: "simulated planner \"seed 1\"".into(),
            x_label: "level".into(),
            y_label: "success rate (%)".into(),
            groups: vec!["L1".into(), "L2".into()],
            series: vec![
                Series {
                    name: "LLM-only".into(),
                    values: vec![Some(50.0), Some(12.5)],
                },
                Series {
                    name: "PanelShield".into(),
                    values: vec![Some(100.0), None],
                },
            ],
            y_max: 100.0,
            unit: "%".into(),
            slant_labels: false,
        };
        let svg = c.render();
        well_formed(&svg).unwrap();
        assert!(
            svg.contains("success rate (%)") && svg.contains(">level<"),
            "{svg}"
        );
        assert!(svg.contains("Success &lt;rate&gt; &amp; more"));
        assert_eq!(
            svg.matches("<rect x=").count(),
            1 + 3 + 2,
            "background, three bars, two legend keys"
        );
        let slanted = Chart {
            slant_labels: true,
            ..c.clone()
        }
        .render();
        well_formed(&slanted).unwrap();
        assert!(slanted.contains("rotate(-35"));
        assert!(well_formed("<?xml version=\"1.0\" encoding=\"UTF-8\"?><a><b></a></b>").is_err());
        let slanted = Chart {
            slant_labels: true,
            ..c.clone()
        }
        .render();
        well_formed(&slanted).unwrap();
        assert!(slanted.contains("rotate(-35"));
        assert!(well_formed("<?xml version=\"1.0\" encoding=\"UTF-8\"?><a>&nbsp;</a>").is_err());
        assert_eq!(tick_step(100.0), 20.0);
        assert_eq!(tick_step(12.0), 2.5);
    }
}
