//! hilo-viz tests: pixels of known renders, PNG and GIF files decode with the expected content.

use hilo_model::spatial::Vec3;
use hilo_model::{forward_kinematics, robots, Data};
use hilo_viz::gait_diagram::GaitDiagram;
use hilo_viz::gif_out::GifWriter;
use hilo_viz::plot::{ticks, LinePlot, Series};
use hilo_viz::robot::{draw_robot, RobotStyle};
use hilo_viz::scene::{Camera, Scene};
use hilo_viz::{Canvas, Rgb};

fn tmp(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("hilo-viz-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

fn count(c: &Canvas, color: Rgb, tol: i32) -> usize {
    (0..c.height)
        .flat_map(|y| (0..c.width).map(move |x| (x, y)))
        .filter(|&(x, y)| {
            let p = c.get(x, y);
            (p.0 as i32 - color.0 as i32).abs() <= tol && (p.1 as i32 - color.1 as i32).abs() <= tol && (p.2 as i32 - color.2 as i32).abs() <= tol
        })
        .count()
}

/// Pixels whose hue is dominated by green resp. red (shading only scales a colour).
fn greenish(c: &Canvas) -> usize {
    c.pixels.chunks_exact(3).filter(|p| p[1] as i32 > p[0] as i32 + 60 && p[1] as i32 > p[2] as i32 + 60).count()
}
fn reddish(c: &Canvas) -> usize {
    c.pixels.chunks_exact(3).filter(|p| p[0] as i32 > p[1] as i32 + 60 && (p[1] as i32 - p[2] as i32).abs() < 25).count()
}

fn render_go1(contacts: [bool; 4], lift_fr: bool) -> Canvas {
    let model = robots::go1();
    let mut data = Data::new(&model);
    let mut q = model.standing_configuration();
    if lift_fr {
        q[8] = 0.3; // FR thigh forward
        q[9] = -2.4; // FR knee folded: the foot lifts
    }
    forward_kinematics(&model, &mut data, &q);
    let base = Vec3::new(q[0], q[1], q[2]);
    let mut scene = Scene::new(320, 180, Camera::orbit(base, 1.2, -1.2, 0.35));
    scene.draw_ground(&base, 2.0, 0.25, 0.0);
    draw_robot(&mut scene, &model, &data, &contacts, &RobotStyle::default());
    scene.canvas
}

#[test]
fn robot_is_in_frame_and_feet_change_colour_with_contact() {
    let all_down = render_go1([true; 4], false);
    // the orange trunk covers the image centre region
    let trunk = RobotStyle::default().trunk;
    // orange hue at any shading: r > g > b with clear gaps
    let orange = all_down.pixels.chunks_exact(3).filter(|p| p[0] as i32 > p[1] as i32 + 25 && p[1] as i32 > p[2] as i32 + 20).count();
    assert!(orange > 800, "trunk pixels: {orange} ({trunk:?})");
    let (cx, cy) = (160, 90);
    let centre = (cy - 30..cy + 30).flat_map(|y| (cx - 50..cx + 50).map(move |x| (x, y))).filter(|&(x, y)| all_down.get(x, y) != Rgb(214, 228, 240)).count();
    assert!(centre > 3000, "robot not in the centre: {centre}");
    assert!(greenish(&all_down) > 40, "feet in contact should be green");
    assert_eq!(reddish(&all_down), 0);
    let one_up = render_go1([false, true, true, true], true);
    assert!(reddish(&one_up) > 10, "lifted foot should be red");
    assert!(greenish(&one_up) < greenish(&all_down));
    // the sky stays where nothing was drawn
    assert!(count(&all_down, Rgb(214, 228, 240), 0) > 1000);
}

#[test]
fn gif_decodes_with_requested_frames() {
    let path = tmp("anim.gif");
    let mut w = GifWriter::create(&path, 160, 90, 30.0).unwrap();
    for k in 0..7 {
        let mut c = Canvas::new(160, 90, Rgb(255, 255, 255));
        c.rect(10 * k, 10, 20, 20, Rgb(255, 0, 0));
        w.add_frame(&c).unwrap();
    }
    assert!(w.add_frame(&Canvas::new(10, 10, Rgb(0, 0, 0))).is_err(), "wrong size must be rejected");
    assert_eq!(w.finish().unwrap(), 7);
    let mut opts = gif::DecodeOptions::new();
    opts.set_color_output(gif::ColorOutput::RGBA);
    let mut dec = opts.read_info(std::fs::File::open(&path).unwrap()).unwrap();
    let mut frames = 0;
    while let Some(f) = dec.read_next_frame().unwrap() {
        assert_eq!((f.width, f.height), (160, 90));
        assert_eq!(f.delay, 3);
        // the red square moved 10 px per frame
        let x = 10 * frames + 15;
        let i = 4 * (20 * 160 + x);
        assert_eq!(&f.buffer[i..i + 3], &[255, 0, 0]);
        frames += 1;
    }
    assert_eq!(frames, 7);
}

#[test]
fn line_plot_png_has_series_colours_and_decodes() {
    let path = tmp("plot.png");
    let xs: Vec<(f64, f64)> = (0..50).map(|i| (i as f64, (i as f64 * 0.2).sin())).collect();
    let p = LinePlot::new("return", "iteration", "mean return").with(Series::line("ppo", xs.clone())).with(Series::line_markers("ars", xs.iter().map(|(x, y)| (*x, y * 0.5)).collect()));
    p.save(&path).unwrap();
    let dec = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(&path).unwrap()));
    let mut r = dec.read_info().unwrap();
    let mut buf = vec![0; r.output_buffer_size().unwrap()];
    let info = r.next_frame(&mut buf).unwrap();
    assert_eq!((info.width, info.height), (800, 500));
    let blue = buf.chunks_exact(3).filter(|p| p == &[31, 119, 180]).count();
    let orange = buf.chunks_exact(3).filter(|p| p == &[255, 127, 14]).count();
    assert!(blue > 200 && orange > 200, "series pixels: {blue} {orange}");
    let empty = LinePlot::new("x", "a", "b").with(Series::line("nan", vec![(f64::NAN, 1.0)]));
    assert!(empty.render().is_err());
}

#[test]
fn nice_ticks() {
    assert_eq!(ticks(0.0, 10.0), vec![0.0, 2.0, 4.0, 6.0, 8.0, 10.0]);
    let t = ticks(-0.37, 0.91);
    assert!(t[0] <= -0.37 && *t.last().unwrap() >= 0.91);
    assert!((t[1] - t[0] - 0.2).abs() < 1e-12 || (t[1] - t[0] - 0.5).abs() < 1e-12);
}

#[test]
fn gait_diagram_draws_stance_bars() {
    // trot: FR+RL then FL+RR, 0.25 s each, sampled at 10 ms
    let contacts: Vec<Vec<bool>> = (0..100).map(|k| {
        let a = (k / 25) % 2 == 0;
        vec![a, !a, !a, a]
    }).collect();
    let g = GaitDiagram { title: "trot".into(), legs: vec!["FR".into(), "FL".into(), "RR".into(), "RL".into()], dt: 0.01, contacts };
    let c = g.render().unwrap();
    let dark = |x: usize, lane: usize| c.get(x, 40 + lane * 40 + 20) == Rgb(50, 50, 50);
    // early in the first quarter second FR is in stance, FL is not
    let x = 60 + 30;
    assert!(dark(x, 0) && !dark(x, 1) && !dark(x, 2) && dark(x, 3));
    let bad = GaitDiagram { title: "x".into(), legs: vec!["FR".into()], dt: 0.01, contacts: vec![vec![true, false]] };
    assert!(bad.render().is_err());
}

#[test]
fn robot_gif_streams_frames_over_stairs() {
    use hilo_viz::animation::{Ground, RobotGif};
    let model = robots::go1();
    let path = tmp("walk.gif");
    let mut g = RobotGif::create(&path, &model, 160, 90, 30.0).unwrap();
    let stairs = |x: f64, _y: f64| if x > 0.5 { ((x - 0.5) / 0.3).floor() * 0.1 + 0.1 } else { 0.0 };
    let ground = Ground::Heights { height: &stairs, floor: -0.5, tile: 0.1 };
    let mut q = model.standing_configuration();
    for k in 0..5 {
        q[0] = 0.05 * k as f64;
        g.push(&q, &[k % 2 == 0, true, true, k % 2 == 1], Some(Vec3::new(0.5, 0.0, 0.0)), &ground).unwrap();
    }
    let mut bad = q.clone();
    bad[0] = f64::NAN;
    assert!(g.push(&bad, &[true; 4], None, &Ground::Flat).is_err());
    assert_eq!(g.finish().unwrap(), 5);
    let dec = gif::DecodeOptions::new().read_info(std::fs::File::open(&path).unwrap()).unwrap();
    assert_eq!((dec.width(), dec.height()), (160, 90));
}

#[cfg(feature = "rerun")]
#[test]
fn rerun_recording_is_written_and_decodes() {
    use hilo_viz::rrd::{RrdRecorder, RrdSample};
    let model = robots::go1();
    let path = tmp("run.rrd");
    let mut r = RrdRecorder::create(&path, &model, "hilo_test").unwrap();
    let mut q = model.standing_configuration();
    for k in 0..10 {
        q[0] = 0.01 * k as f64;
        let forces = [Vec3::new(0.0, 0.0, 30.0); 4];
        r.log(&RrdSample { time: k as f64 * 0.01, q: &q, contacts: &[true, k % 2 == 0, true, true], contact_forces: &forces, command_velocity: Vec3::new(0.5, 0.0, 0.0), base_velocity: Vec3::new(0.4, 0.0, 0.0), scalars: &[("reward/alive", 1.0)] }).unwrap();
    }
    r.finish().unwrap();
    let bytes = std::fs::read(&path).unwrap();
    assert_eq!(&bytes[..3], b"RRF", "not an .rrd file");
    // re-read with the SDK's decoder: every message decodes and there are many of them
    let reader = std::io::BufReader::new(std::fs::File::open(&path).unwrap());
    let msgs: Vec<_> = rerun::external::re_log_encoding::DecoderApp::decode_lazy(reader).collect::<Result<_, _>>().expect("decodes");
    assert!(msgs.len() > 10, "only {} messages", msgs.len());
}
