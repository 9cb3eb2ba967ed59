//! Renders a Go1 pose to /tmp/vizcheck/go1.png (a quick visual check of the renderer).
use hilo_model::spatial::Vec3;
use hilo_model::{forward_kinematics, robots, Data};
use hilo_viz::robot::{draw_robot, RobotStyle};
use hilo_viz::scene::{Camera, Scene};
fn main() {
    let model = robots::go1();
    let mut data = Data::new(&model);
    let mut q = model.standing_configuration();
    q[8] = 0.3;
    q[9] = -2.4;
    forward_kinematics(&model, &mut data, &q);
    let base = Vec3::new(q[0], q[1], q[2]);
    let mut scene = Scene::new(640, 360, Camera::orbit(base, 1.2, -1.2, 0.35));
    scene.draw_ground(&base, 2.0, 0.25, 0.0);
    draw_robot(&mut scene, &model, &data, &[false, true, true, true], &RobotStyle::default());
    std::fs::create_dir_all("/tmp/vizcheck").unwrap();
    scene.canvas.save_png(std::path::Path::new("/tmp/vizcheck/go1.png")).unwrap();
    let stairs = |x: f64, _y: f64| if x > 0.3 { ((x - 0.3) / 0.3).floor() * 0.1 + 0.1 } else { 0.0 };
    let mut scene = Scene::new(640, 360, Camera::orbit(base, 1.6, -1.9, 0.35));
    scene.draw_height_tiles(&base, 3.0, 0.1, -0.5, &stairs);
    draw_robot(&mut scene, &model, &data, &[false, true, true, true], &RobotStyle::default());
    scene.canvas.save_png(std::path::Path::new("/tmp/vizcheck/stairs.png")).unwrap();
}
