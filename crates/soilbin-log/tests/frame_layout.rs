//! `/particles` frames carry velocity and the stable id in a checked layout; a cloud whose points
//! are not whole is refused rather than read past its end.

use foxglove::messages::PointCloud;
use foxglove::{Decode, Encode};
use soilbin_log::{
    decode_cloud, decode_particles, read_messages, LogWriter, ParticleFrame, RunInfo,
};

type Res = Result<(), Box<dyn std::error::Error>>;

#[test]
fn frames_carry_velocity_and_id_in_a_checked_layout() -> Res {
    let path = std::env::temp_dir().join(format!("soilbin-cloud-{}.mcap", std::process::id()));
    let mut w = LogWriter::create(&path, &RunInfo::default())?;
    let f = ParticleFrame {
        positions: vec![[1.0, 2.0, 3.0], [4.0, 5.0, 6.0]],
        radius: vec![0.5, 0.25],
        speed: vec![5.0, 0.0],
        material: vec![0.0, 1.0],
        velocity: vec![[3.0, 4.0, 0.0], [0.0, 0.0, 0.0]],
    };
    w.particles(0.5, &f)?;
    w.finish()?;
    let m = read_messages(&path, &["/particles"])?.messages;
    let _ = std::fs::remove_file(&path);
    let c = decode_cloud(&m[0].data)?;
    assert_eq!((c.stride, c.len()), (soilbin_log::POINT_STRIDE as usize, 2));
    let at = |name: &str| c.offset(name).ok_or(format!("no field {name}"));
    let f32_at = |i, name| -> Result<f32, String> { Ok(f32::from_le_bytes(c.word(i, at(name)?))) };
    assert_eq!(
        [f32_at(0, "vx")?, f32_at(0, "vy")?, f32_at(0, "vz")?],
        [3.0, 4.0, 0.0]
    );
    assert_eq!(f32_at(1, "z")?, 6.0);
    assert_eq!(u32::from_le_bytes(c.word(1, at("id")?)), 1);
    assert!(c.fields.iter().any(|f| f.0 == "id" && f.2 == 5)); // foxglove UINT32
    assert_eq!(
        decode_particles(&m[0].data)?[1],
        [4.0, 5.0, 6.0, 0.25, 0.0, 1.0]
    );
    let mut cloud = PointCloud::decode(m[0].data.as_slice())?;
    cloud.data = cloud.data[..cloud.data.len() - 3].to_vec().into();
    let mut bytes = Vec::new();
    cloud.encode(&mut bytes)?;
    let e = decode_cloud(&bytes)
        .map(|_| ())
        .err()
        .ok_or("a partial point was read")?;
    assert!(e.to_string().contains("not a whole number"), "{e}");
    Ok(())
}
