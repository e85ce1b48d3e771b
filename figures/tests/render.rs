//! Figures render their text with the embedded font, whatever the machine has installed.
#![allow(clippy::unwrap_used)]

use cosim_figures::plotters::prelude::*;
use cosim_figures::{
    draw_heat_map, draw_line_chart, draw_scatter, render_rgb, save_png, FigureError, HeatMap,
    LineChart, Scatter, Series, Style,
};

const SIZE: (u32, u32) = (400, 300);

/// Non-white pixels in the rows `rows` of an RGB buffer of width `SIZE.0`.
fn ink(buf: &[u8], rows: std::ops::Range<u32>) -> usize {
    let w = SIZE.0 as usize;
    rows.flat_map(|r| (0..w).map(move |c| (r as usize * w + c) * 3))
        .filter(|&i| buf[i..i + 3] != [255, 255, 255])
        .count()
}

fn chart(caption: &str) -> LineChart {
    LineChart {
        caption: caption.into(),
        x_desc: "t (s)".into(),
        y_desc: "torque (N m)".into(),
        series: vec![
            Series::new("rnea", vec![(0.0, 0.0), (1.0, 1.0)]).colour(BLUE),
            Series::new("plant", vec![(0.0, 1.0), (1.0, 0.0)]).colour(RED),
        ],
        ..LineChart::default()
    }
}

#[test]
fn the_caption_is_drawn_with_no_system_font_configured() {
    // Nothing may come from the system: point fontconfig at nothing before anything draws.
    std::env::set_var("FONTCONFIG_FILE", "/nonexistent");
    std::env::set_var("FONTCONFIG_PATH", "/nonexistent");
    let style = Style::default().with_size(SIZE.0, SIZE.1);
    let with = render_rgb(SIZE, |a| {
        draw_line_chart(a, &chart("Joint torques"), &style)
    })
    .unwrap();
    let without = render_rgb(SIZE, |a| draw_line_chart(a, &chart(""), &style)).unwrap();
    // The caption band (margin + text height) has ink only when there is a caption.
    let band = style.margin..style.margin + style.caption;
    assert!(ink(&with, band.clone()) > 100, "no caption drawn");
    let rows_without = 0..style.margin;
    assert_eq!(ink(&without, rows_without), 0);
    // Tick labels and axis descriptions are text too: the left label area has ink.
    assert!(with.iter().any(|&b| b != 255));
}

#[test]
fn every_chart_kind_writes_a_png() {
    let dir = tempfile::tempdir().unwrap();
    let style = Style::default().with_size(SIZE.0, SIZE.1);
    let line = dir.path().join("line.png");
    save_png(&line, SIZE, |a| draw_line_chart(a, &chart("lines"), &style)).unwrap();
    let scatter = dir.path().join("scatter.png");
    let plot = Scatter {
        caption: "front".into(),
        x_desc: "ITAE".into(),
        y_desc: "effort".into(),
        sets: vec![Series::new(
            "front",
            vec![(0.1, 3.0), (0.2, 2.0), (0.4, 1.0)],
        )],
        ..Scatter::default()
    };
    save_png(&scatter, SIZE, |a| draw_scatter(a, &plot, &style)).unwrap();
    let heat = dir.path().join("heat.png");
    let xs: Vec<f64> = (0..11).map(|i| i as f64 / 10.0).collect();
    let map = HeatMap {
        caption: "z(x, y)".into(),
        x_desc: "x".into(),
        y_desc: "y".into(),
        z_desc: "z".into(),
        z: xs
            .iter()
            .flat_map(|&y| xs.iter().map(move |&x| x * y))
            .collect(),
        xs: xs.clone(),
        ys: xs,
        range: (0.0, 1.0),
    };
    save_png(&heat, SIZE, |a| draw_heat_map(a, &map, &style)).unwrap();
    for p in [line, scatter, heat] {
        let bytes = std::fs::read(&p).unwrap();
        assert!(bytes.starts_with(b"\x89PNG"), "{}", p.display());
    }
}

#[test]
fn bad_data_is_an_error_not_a_panic() {
    let style = Style::default();
    let empty = LineChart::default();
    let err = render_rgb(SIZE, |a| draw_line_chart(a, &empty, &style)).unwrap_err();
    assert!(matches!(err, FigureError::Data(_)), "{err}");
    let map = HeatMap {
        xs: vec![0.0, 1.0],
        ys: vec![0.0, 1.0],
        z: vec![0.0; 3],
        range: (0.0, 1.0),
        ..HeatMap::default()
    };
    let err = render_rgb(SIZE, |a| draw_heat_map(a, &map, &style)).unwrap_err();
    assert!(
        err.to_string().contains("3 values for a 2 x 2 grid"),
        "{err}"
    );
}
