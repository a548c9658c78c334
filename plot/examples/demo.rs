use plot::*;
fn main() {
    let dir = std::path::Path::new("/tmp/plotdemo");
    let bins: Vec<Bin> = (0..10)
        .map(|i| Bin {
            lo: i as f64,
            hi: i as f64 + 1.0,
            count: (i * i) as f64,
        })
        .collect();
    histogram(&dir.join("h.png"), "hist", "x", &bins, true).unwrap();
    let bars = vec![
        (
            "collision".to_string(),
            vec![
                Bar {
                    label: "A".into(),
                    value: 3.0,
                    interval: Some((2.0, 4.0)),
                },
                Bar {
                    label: "B".into(),
                    value: 2.0,
                    interval: Some((1.0, 3.0)),
                },
            ],
        ),
        (
            "offroad".to_string(),
            vec![
                Bar {
                    label: "A".into(),
                    value: 1.0,
                    interval: None,
                },
                Bar {
                    label: "B".into(),
                    value: 1.5,
                    interval: None,
                },
            ],
        ),
    ];
    grouped_bars(&dir.join("b.png"), "bars", "%", &bars).unwrap();
    let axes: Vec<String> = ["safety", "progress", "comfort", "adherence"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    radar(
        &dir.join("r.png"),
        "radar",
        &axes,
        &[
            ("A".into(), vec![0.2, 0.5, 1.0, 0.7]),
            ("B".into(), vec![0.6, 0.3, 0.4, 0.9]),
        ],
    )
    .unwrap();
}
