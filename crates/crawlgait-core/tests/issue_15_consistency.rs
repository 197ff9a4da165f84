//! Issue 15: the thesis's V-REP torque table judged by its consistency with our statics at its
//! own poses. Reads `reference/vrep3_TorqueTable1_5deg.txt` from the shared folder
//! (`CRAWLGAIT_SHARED`) and is skipped with a note without it.

mod common;

use crawlgait_core::kinematics::crawl_model::CrawlModel;
use crawlgait_core::statics::consistency::summary::summarize;
use crawlgait_core::statics::consistency::table::{
    PoseCheck, TableConsistencySettings, table_consistency,
};
use crawlgait_core::statics::table::TorqueTable;

#[test]
fn the_thesis_table_checked_at_its_own_poses() {
    let Some(path) = common::shared_file("reference/vrep3_TorqueTable1_5deg.txt") else {
        return;
    };
    let table = TorqueTable::load(&path).unwrap();
    let (model, _) = CrawlModel::nao().unwrap();
    let settings = TableConsistencySettings::new(&model);
    let result = table_consistency(&model, &table, &settings).unwrap();
    // Four torque columns: every one of the 16 sign conventions searched, the table's own first.
    assert!(result.searched);
    assert_eq!(result.conventions.len(), 16);
    assert_eq!(result.conventions[0], vec![1.0; 4]);
    let summary = summarize(&result, &table.grid, 0.05);
    eprintln!("{summary:#?}");
    assert_eq!(summary.poses, 1_430);
    // The NaN row has no data; every other pose was rebuilt from its own angles.
    assert_eq!(summary.no_data, 1);
    assert!(summary.counted > 100, "{}", summary.counted);
    // The thesis code closed its chain at 430 mm: its angles give about that on our links.
    assert!(
        (0.40..0.46).contains(&summary.elbow_distance_range_m[0])
            && (0.40..0.46).contains(&summary.elbow_distance_range_m[1]),
        "{:?}",
        summary.elbow_distance_range_m
    );
    // The best convention is at least as good as the table's own, and the scores are sorted
    // consistently with it.
    assert!(summary.best_rms_distance_nm <= summary.own_rms_distance_nm);
    for pose in result
        .poses
        .iter()
        .filter(|p| p.check == PoseCheck::Checked)
    {
        assert_eq!(pose.conventions.len(), 16);
        assert!(pose.conventions.iter().all(|c| c.distance_nm >= 0.0));
    }
}
