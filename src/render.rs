//! SVG drawings of snapshots: the die, every grain outline, base grains shaded, and
//! optionally arches as segments joining the centres of mutually stable grains.
//!
//! Drawn in the die's frame (1 user unit = 1 diameter) with the y axis flipped, so that the
//! file scales to any size without losing precision.

use crate::snapshot::Snapshot;
use std::fmt::Write;

/// An arch to draw: its grain ids and the segments (pairs of ids) joining mutually stable
/// grains.
#[derive(Clone, Debug, Default)]
pub struct ArchDrawing {
    /// Grain ids of the arch.
    pub grains: Vec<usize>,
    /// Pairs of mutually stable grains.
    pub segments: Vec<(usize, usize)>,
}

/// What to draw.
#[derive(Clone, Debug, Default)]
pub struct RenderOptions {
    /// Only this rectangle `(x0, y0, x1, y1)` of the die (diameters); the whole bed if `None`.
    pub crop: Option<(f64, f64, f64, f64)>,
    /// Arches to draw.
    pub arches: Vec<ArchDrawing>,
    /// Pixels per diameter of the nominal size (default 16).
    pub scale: Option<f64>,
    /// Draw a bar one mean diameter long, labelled, in the lower left corner of the view
    /// (figures that place their own bar outside the drawing leave it off).
    pub scale_bar: bool,
}

const BASE_FILL: &str = "#9c9c9c";
const GRAIN_FILL: &str = "#f1e4c3";
const ARCH_FILL: &str = "#f4a582";
const ARCH_LINE: &str = "#b2182b";

/// The SVG text of `snap`.
pub fn svg(snap: &Snapshot, opt: &RenderOptions) -> String {
    let w = snap.die.width;
    let top = snap
        .grains
        .iter()
        .map(|g| g.y + g.radius)
        .fold(0.0, f64::max)
        + 1.0;
    let (x0, y0, x1, y1) = opt.crop.unwrap_or((-0.5, -0.5, w + 0.5, top));
    let (vw, vh) = (x1 - x0, y1 - y0);
    let scale = opt.scale.unwrap_or(16.0);
    let in_arch: std::collections::HashSet<usize> = opt
        .arches
        .iter()
        .flat_map(|a| a.grains.iter().copied())
        .collect();
    let mut s = String::new();
    let _ = writeln!(
        s,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{:.0}" height="{:.0}" viewBox="{x0} {} {vw} {vh}">"#,
        vw * scale,
        vh * scale,
        -y1
    );
    let _ = writeln!(
        s,
        "<title>{} bed, {} grains, W = {:.3}</title>",
        snap.shape,
        snap.grains.len(),
        w
    );
    let _ = writeln!(s, r#"<g transform="scale(1,-1)">"#);
    let _ = writeln!(
        s,
        r##"<path d="M 0 {top:.3} L 0 0 L {w:.6} 0 L {w:.6} {top:.3}" fill="none" stroke="#222" stroke-width="0.08"/>"##
    );
    let visible = |g: &crate::snapshot::GrainRecord| {
        g.x + g.radius >= x0 && g.x - g.radius <= x1 && g.y + g.radius >= y0 && g.y - g.radius <= y1
    };
    // Each shape family draws its own outline: a disk its circle, a polygon (regular or from
    // a shape file) its vertices as recorded (checked against the pose on load).
    let disks = snap.class() == crate::shape::ShapeClass::Disk;
    for g in snap.grains.iter().filter(|g| visible(g)) {
        let fill = if g.fixed {
            BASE_FILL
        } else if in_arch.contains(&g.id) {
            ARCH_FILL
        } else {
            GRAIN_FILL
        };
        if disks {
            let _ = writeln!(
                s,
                r##"<circle cx="{:.5}" cy="{:.5}" r="{:.5}" fill="{fill}" stroke="#333" stroke-width="0.03"/>"##,
                g.x, g.y, g.radius
            );
        } else {
            s.push_str(r#"<polygon points=""#);
            for (k, v) in g.vertices.iter().enumerate() {
                let sep = if k == 0 { "" } else { " " };
                let _ = write!(s, "{sep}{:.5},{:.5}", v[0], v[1]);
            }
            let _ = writeln!(
                s,
                r##"" fill="{fill}" stroke="#333" stroke-width="0.03"/>"##
            );
        }
    }
    for arch in &opt.arches {
        for &(a, b) in &arch.segments {
            let (ga, gb) = (&snap.grains[a], &snap.grains[b]);
            let _ = writeln!(
                s,
                r#"<line x1="{:.5}" y1="{:.5}" x2="{:.5}" y2="{:.5}" stroke="{ARCH_LINE}" stroke-width="0.08" stroke-linecap="round"/>"#,
                ga.x, ga.y, gb.x, gb.y
            );
        }
    }
    s.push_str("</g>\n");
    if opt.scale_bar {
        // In the unflipped frame: svg y = -world y. The bar sits a third of a diameter
        // inside the view's lower left corner, on a white band so that grains do not hide it.
        let (bx, by) = (x0 + 0.3, -y0 - 0.35);
        let _ = writeln!(
            s,
            r#"<g class="scale-bar"><rect x="{:.3}" y="{:.3}" width="3.4" height="0.6" fill="white" fill-opacity="0.85"/><line x1="{bx:.3}" y1="{by:.3}" x2="{:.3}" y2="{by:.3}" stroke="black" stroke-width="0.1"/><text x="{:.3}" y="{:.3}" font-family="sans-serif" font-size="0.4">1 diameter</text></g>"#,
            bx - 0.15,
            by - 0.3,
            bx + 1.0,
            bx + 1.15,
            by + 0.14
        );
    }
    s.push_str("</svg>\n");
    s
}

/// The whole bed of `snap` as a page of its own (`final.svg`, `snapshot.svg`): default
/// options with the one-diameter scale bar.
pub fn page(snap: &Snapshot) -> String {
    svg(
        snap,
        &RenderOptions {
            scale_bar: true,
            ..Default::default()
        },
    )
}

/// The arches of a snapshot, ready to draw: grains and mutually stable pairs.
pub fn arch_drawings(snap: &Snapshot) -> Vec<ArchDrawing> {
    let set = crate::arches::find_arches(&snap.grain_supports());
    set.arches
        .iter()
        .map(|a| ArchDrawing {
            grains: a.clone(),
            segments: set
                .pairs
                .iter()
                .filter(|p| a.binary_search(&p.0).is_ok())
                .copied()
                .collect(),
        })
        .collect()
}
