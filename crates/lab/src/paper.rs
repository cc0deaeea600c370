//! The paper's published numbers (Tables 4-7), printed beside ours in the report.

/// Table 4: success rate (%) in Scenario A by reward combination (ASN, AS, AN, SN) at
/// 50k, 100k, 150k, 200k steps.
pub const TABLE4: [(u64, [f64; 4]); 4] = [
    (50_000, [31.0, 17.0, 12.0, 2.0]),
    (100_000, [55.0, 28.0, 22.0, 5.0]),
    (150_000, [72.0, 35.0, 28.0, 3.0]),
    (200_000, [82.0, 44.0, 31.0, 6.0]),
];

/// Table 5: the same in Scenario B at 50k ... 300k steps.
pub const TABLE5: [(u64, [f64; 4]); 6] = [
    (50_000, [25.0, 13.0, 6.0, 1.0]),
    (100_000, [39.0, 19.0, 11.0, 2.0]),
    (150_000, [56.0, 24.0, 16.0, 2.0]),
    (200_000, [66.0, 29.0, 19.0, 3.0]),
    (250_000, [72.0, 33.0, 23.0, 2.0]),
    (300_000, [79.0, 39.0, 26.0, 2.0]),
];

/// Table 6: inference in Scenario A, (SR, TR, CR) % for RE-PPO, OMI-PPO, DRPAR-PPO, PPO.
pub const TABLE6: [[f64; 3]; 4] = [
    [82.0, 15.0, 3.0],
    [66.0, 29.0, 5.0],
    [65.0, 30.0, 5.0],
    [43.0, 47.0, 10.0],
];

/// Table 7: the same in Scenario B.
pub const TABLE7: [[f64; 3]; 4] = [
    [79.0, 17.0, 4.0],
    [64.0, 31.0, 5.0],
    [60.0, 32.0, 8.0],
    [40.0, 47.0, 13.0],
];
