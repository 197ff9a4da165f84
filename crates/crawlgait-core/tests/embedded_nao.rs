//! The embedded Nao's parsed model (`robots/nao.model.json`) is what its URDF gives.
//!
//! Make the file anew after changing `robots/nao.urdf` or the URDF reader:
//! `CRAWLGAIT_WRITE_NAO_MODEL=1 cargo test -p crawlgait-core --test embedded_nao`.

use crawlgait_core::model::nao::{NAO_MODEL_JSON, NAO_URDF, embedded_nao_model, nao_model_json};
use crawlgait_core::model::urdf::from_urdf_str;

#[test]
fn the_embedded_nao_model_is_current() {
    let expected = nao_model_json().unwrap();
    if std::env::var_os("CRAWLGAIT_WRITE_NAO_MODEL").is_some() {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("robots/nao.model.json");
        std::fs::write(&path, &expected).unwrap();
        return;
    }
    assert!(
        NAO_MODEL_JSON == expected,
        "robots/nao.model.json is not what robots/nao.urdf and the URDF reader give: make it \
         anew with CRAWLGAIT_WRITE_NAO_MODEL=1 cargo test -p crawlgait-core --test embedded_nao"
    );
    assert!(embedded_nao_model().is_some(), "the key is current");
}

#[test]
fn the_embedded_model_loads_bit_for_bit_as_the_urdf_parses() {
    if std::env::var_os("CRAWLGAIT_WRITE_NAO_MODEL").is_some() {
        return; // the file compiled in is the one being replaced
    }
    let parsed = from_urdf_str(NAO_URDF, "<embedded nao>").unwrap();
    let Some(loaded) = embedded_nao_model() else {
        panic!("robots/nao.model.json is stale (see the_embedded_nao_model_is_current)");
    };
    // Serialised again, the loaded model is the parsed one's text: every float is the same bits
    // (the text is the shortest round-trip form, read back exactly).
    let text = |m| serde_json::to_string(m).unwrap();
    assert_eq!(text(&loaded), text(&parsed));
    assert_eq!(loaded.total_mass().to_bits(), parsed.total_mass().to_bits());
    for (a, b) in loaded.joints().iter().zip(parsed.joints()) {
        assert_eq!(a.name, b.name);
        assert_eq!(a.limits, b.limits);
        let (ma, mb) = (a.origin.to_homogeneous(), b.origin.to_homogeneous());
        assert!(
            ma.iter()
                .zip(mb.iter())
                .all(|(x, y)| x.to_bits() == y.to_bits())
        );
    }
    for (a, b) in loaded.bodies().iter().zip(parsed.bodies()) {
        assert_eq!(a.mass.to_bits(), b.mass.to_bits());
        assert!(
            a.inertia
                .iter()
                .zip(b.inertia.iter())
                .all(|(x, y)| x.to_bits() == y.to_bits())
        );
    }
    // The name indices answer the same.
    for joint in parsed.joints() {
        assert_eq!(
            loaded.joint_id(&joint.name).unwrap(),
            parsed.joint_id(&joint.name).unwrap()
        );
    }
    for frame in parsed.frames() {
        assert_eq!(
            loaded.frame_id(&frame.name).unwrap(),
            parsed.frame_id(&frame.name).unwrap()
        );
    }
}

/// A serialised model with inconsistent indices is refused, naming what is wrong, so that no
/// index read from a file can panic an algorithm.
#[test]
fn a_model_with_inconsistent_indices_does_not_deserialise() {
    use crawlgait_core::model::robot::RobotModel;
    let parsed = from_urdf_str(NAO_URDF, "<embedded nao>").unwrap();
    let good = serde_json::to_value(&parsed).unwrap();
    assert!(serde_json::from_value::<RobotModel>(good.clone()).is_ok());
    type Corruption = (&'static str, fn(&mut serde_json::Value));
    let corruptions: [Corruption; 5] = [
        ("does not move body", |m| {
            m["joints"][3]["child_body"] = 99.into()
        }),
        ("mimics", |m| {
            let j = m["joints"]
                .as_array()
                .unwrap()
                .iter()
                .position(|j| !j["mimic"].is_null())
                .unwrap();
            m["joints"][j]["mimic"]["leader"] = 500.into();
        }),
        ("frame", |m| m["frames"][0]["body"] = 1000.into()),
        ("bodies for", |m| {
            m["bodies"].as_array_mut().unwrap().pop();
        }),
        ("joint name index", |m| {
            m["joint_index"]["HeadYaw"] = 7.into()
        }),
    ];
    for (expected, corrupt) in corruptions {
        let mut value = good.clone();
        corrupt(&mut value);
        let message = serde_json::from_value::<RobotModel>(value)
            .unwrap_err()
            .to_string();
        assert!(
            message.contains("robot model") && message.contains(expected),
            "{expected}: {message}"
        );
    }
}
