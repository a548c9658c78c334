//! The GIF as a viewer sees it: decoded frame by frame, one frame per simulated step, the
//! collision marked from the step the metrics flag it and not before, the event actor
//! ringed, on a synthetic event scene; and a real WOMD scene drawn the same way.

use eval::{evaluate, EvalConfig, Rollout, SdcDriver};
use render::decode::composite_frames;
use render::{default_steps, palette, write_filmstrip, write_gif, Episode, Options, Panel};
use sim::env::{EPISODE_STEPS, INIT_STEPS};

fn rollout(scenario: &womd::Scenario, driver: SdcDriver) -> Rollout {
    let cfg = EvalConfig {
        keep_rollouts: vec![scenario.id.clone()],
        ..EvalConfig::default()
    };
    evaluate(std::slice::from_ref(scenario), driver, &cfg)
        .unwrap()
        .rollouts
        .remove(0)
}

/// Pixels of `colour` in columns `x0..x1` of `frame`.
fn count_in(frame: &render::canvas::Canvas, x0: usize, x1: usize, colour: u8) -> usize {
    (0..frame.height)
        .flat_map(|y| (x0..x1).map(move |x| (x, y)))
        .filter(|&(x, y)| frame.get(x, y) == Some(colour))
        .count()
}

#[test]
fn a_collision_is_marked_from_its_step_on_and_the_event_actor_is_ringed() {
    let cfg = synth::SynthConfig {
        scenarios: 60,
        seed: 11,
        ..synth::SynthConfig::default()
    };
    // An event scene where constant velocity collides and the logged driver does not.
    let (g, cv, log) = (0..cfg.scenarios)
        .map(|i| synth::generate_scenario(&cfg, i).unwrap())
        .filter(|g| g.event != synth::Event::None)
        .find_map(|g| {
            let cv = rollout(&g.scenario, SdcDriver::ConstantVelocity);
            let collided = cv.waymax.steps.collision.iter().any(|&c| c);
            collided.then(|| {
                let log = rollout(&g.scenario, SdcDriver::ExpertLog);
                (g, cv, log)
            })
        })
        .expect("an event scene where constant velocity collides");
    assert!(
        !log.waymax.steps.collision.iter().any(|&c| c)
            && !log.study.steps.collision.iter().any(|&c| c)
    );
    let actor = render::event_actor(&g.scenario, &cv.scene).expect("the event actor");
    let track = g.scenario.objects.id[g.event_object.unwrap()];
    assert_eq!(cv.scene.metadata.id[actor], track);

    let panels = [
        Panel {
            rollout: &cv,
            label: "constant_velocity",
        },
        Panel {
            rollout: &log,
            label: "expert_log",
        },
    ];
    let opts = Options::default();
    let mut ep = Episode::new(&panels, Some(actor), opts).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("episode.gif");
    let summary = write_gif(&path, &mut ep).unwrap();
    assert_eq!(summary.frames, EPISODE_STEPS);
    let frames = composite_frames(&std::fs::read(&path).unwrap()).unwrap();
    assert_eq!(frames.len(), EPISODE_STEPS, "one frame per simulated step");
    assert_eq!((frames[0].width, frames[0].height), ep.frame_size());
    for (k, f) in frames.iter().enumerate() {
        assert_eq!(
            f,
            &ep.frame(INIT_STEPS + k),
            "frame {k} decodes to what was drawn"
        );
    }

    let first = |flags: &[bool]| flags.iter().position(|&c| c);
    let hit = [
        first(&cv.waymax.steps.collision),
        first(&cv.study.steps.collision),
    ]
    .into_iter()
    .flatten()
    .min()
    .unwrap();
    assert_eq!(ep.first_collision(), vec![Some(hit), None]);
    let k_hit = hit - INIT_STEPS;
    let split = opts.map_px;
    for (k, f) in frames.iter().enumerate() {
        let marked = count_in(f, 0, split, palette::COLLISION);
        if k < k_hit {
            assert_eq!(
                marked,
                0,
                "frame {k} (step {}) is before the collision",
                INIT_STEPS + k
            );
        }
        assert_eq!(
            count_in(f, split, f.width, palette::COLLISION),
            0,
            "the logged driver never collides"
        );
    }
    assert!(
        count_in(&frames[k_hit], 0, split, palette::COLLISION) > 50,
        "the collision frame is marked"
    );
    // Every later flagged step is marked too.
    for t in hit..cv.sim.num_steps {
        if cv.waymax.steps.collision[t] || cv.study.steps.collision[t] {
            let marked = count_in(&frames[t - INIT_STEPS], 0, split, palette::COLLISION);
            assert!(marked > 50, "step {t} is flagged and marked ({marked} px)");
        }
    }
    // The SDC in its panel's colour in every frame; the event actor ringed while valid.
    assert!(frames
        .iter()
        .all(|f| count_in(f, 0, split, palette::driver(0)) > 0));
    assert!(frames
        .iter()
        .all(|f| count_in(f, split, f.width, palette::driver(1)) > 0));
    let valid = |t: usize| cv.sim.valid[cv.sim.idx(actor, t)];
    let ringed = (0..frames.len())
        .filter(|&k| valid(INIT_STEPS + k))
        .collect::<Vec<_>>();
    assert!(!ringed.is_empty());
    assert!(ringed
        .iter()
        .all(|&k| count_in(&frames[k], 0, split, palette::EVENT) > 0));

    let strip = dir.path().join("episode.png");
    let steps = default_steps(cv.sim.num_steps, 6);
    write_filmstrip(&strip, &mut ep, &steps).unwrap();
    assert!(
        write_filmstrip(&strip, &mut ep, &[95]).is_err(),
        "a step past the episode"
    );
    let decoder = png::Decoder::new(std::fs::File::open(&strip).unwrap());
    let info = decoder.read_info().unwrap().info().clone();
    let (pw, ph) = ep.panel_size();
    assert_eq!(info.width as usize, 6 * pw + 5 * 4);
    assert_eq!(info.height as usize, 2 * ph + 4);
}

#[test]
fn panels_of_different_scenarios_are_refused() {
    let cfg = synth::SynthConfig {
        scenarios: 2,
        seed: 3,
        ..synth::SynthConfig::default()
    };
    let a = rollout(
        &synth::generate_scenario(&cfg, 0).unwrap().scenario,
        SdcDriver::ExpertLog,
    );
    let b = rollout(
        &synth::generate_scenario(&cfg, 1).unwrap().scenario,
        SdcDriver::ExpertLog,
    );
    let err = Episode::new(
        &[
            Panel {
                rollout: &a,
                label: "a",
            },
            Panel {
                rollout: &b,
                label: "b",
            },
        ],
        None,
        Options::default(),
    )
    .unwrap_err();
    assert!(err.to_string().contains("different episodes"), "{err}");
    assert!(Episode::new(&[], None, Options::default()).is_err());
}

#[test]
fn a_real_womd_scene_animates_with_every_frame() {
    let Some(dir) = features::testing::shared_file("data/womd") else {
        return;
    };
    let files = womd::expand_paths(&[dir.display().to_string()]).unwrap();
    let scenario = womd::read_scenarios(&files, womd::ReadOptions::default())
        .map(|r| r.unwrap().1)
        .find(|s| s.num_steps() == eval::episode::SCENARIO_STEPS)
        .expect("a 91-step scene");
    let cv = rollout(&scenario, SdcDriver::ConstantVelocity);
    let log = rollout(&scenario, SdcDriver::ExpertLog);
    let panels = [
        Panel {
            rollout: &cv,
            label: "constant_velocity",
        },
        Panel {
            rollout: &log,
            label: "expert_log",
        },
    ];
    let mut ep = Episode::new(&panels, None, Options::default()).unwrap();
    let out = tempfile::tempdir().unwrap();
    let path = out.path().join("real.gif");
    write_gif(&path, &mut ep).unwrap();
    let frames = composite_frames(&std::fs::read(&path).unwrap()).unwrap();
    assert_eq!(frames.len(), EPISODE_STEPS);
    let split = Options::default().map_px;
    for f in &frames {
        assert!(
            count_in(f, 0, split, palette::ROAD_EDGE) > 100,
            "the real map's road edges"
        );
        assert!(count_in(f, split, f.width, palette::driver(1)) > 0);
    }
    // Both panels draw their SDC and the logged SDC's ghost outline.
    let last = frames.last().unwrap();
    assert!(count_in(last, 0, split, palette::GHOST) > 0);
    assert!(count_in(last, 0, split, palette::driver(0)) > 0);
    assert!(count_in(last, split, last.width, palette::driver(1)) > 0);
}
