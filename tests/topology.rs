//! Connectivity: edges, boundaries, orientation, non-manifold edges, adjacency.

use tvdenoise::generate;
use tvdenoise::topology::Topology;

#[test]
fn closed_cube_is_a_consistent_manifold() {
    let m = generate::cube(3);
    let t = Topology::new(m.n_vertices(), &m.faces);
    assert_eq!(t.n_faces, 108);
    assert_eq!(t.edges.len(), 162); // 3F/2 on a closed triangle mesh
    assert_eq!(t.jump_edges.len(), 162);
    assert_eq!(t.n_boundary_edges, 0);
    assert_eq!(t.n_nonmanifold_edges, 0);
    assert_eq!(t.n_inconsistent_edges, 0);
    assert_eq!(t.n_components, 1);
    assert!(t.jump_edges.iter().all(|e| e.sign == 1.0));
    // Euler: V − E + F = 2.
    assert_eq!(m.n_vertices() as i64 - 162 + 108, 2);
}

#[test]
fn boundary_flips_nonmanifold_duplicates_and_isolated_vertices() {
    // Two triangles sharing an edge, plus a third on the same edge (fin), a duplicate of the
    // first, a flipped neighbour elsewhere and an isolated vertex.
    let positions = [
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [1.0, 1.0, 0.0],
        [0.5, 0.5, 1.0],
        [9.0, 9.0, 9.0],
    ];
    let faces = vec![[0, 1, 2], [2, 1, 3], [1, 4, 2], [0, 1, 2]];
    let t = Topology::new(positions.len(), &faces);
    assert_eq!(t.n_nonmanifold_edges, 1); // edge 1-2 has four faces
                                          // The duplicate shares edges 0-1 and 0-2 with face 0 running the same way; coincident
                                          // faces compare their normals directly (σ = +1), they are not "flipped".
    let dup: Vec<_> = t.jump_edges.iter().filter(|e| e.faces == [0, 3]).collect();
    assert_eq!(dup.len(), 2);
    assert!(dup.iter().all(|e| e.sign == 1.0));
    assert!(t.n_boundary_edges > 0);
    assert_eq!(t.n_unreferenced_vertices(), 1);
    // Every face is linked to some other face: nothing is cut off.
    for f in 0..faces.len() {
        assert!(!t.jumps_of_face(f).is_empty(), "face {f} has no jump edge");
    }
    assert_eq!(t.n_components, 1);
    // Vertex→face adjacency.
    assert_eq!(t.faces_of_vertex(1).len(), 4);
    assert!(t.faces_of_vertex(5).is_empty());

    let flipped = vec![[0, 1, 2], [1, 2, 3]];
    let t = Topology::new(4, &flipped);
    assert_eq!(t.n_inconsistent_edges, 1);
    assert_eq!(t.jump_edges[0].sign, -1.0);
}

#[test]
fn collapsed_faces_make_no_self_edges() {
    let faces = vec![[0, 1, 1], [0, 1, 2]];
    let t = Topology::new(3, &faces);
    assert_eq!(t.n_collapsed_faces, 1);
    assert!(t.edges.iter().all(|e| e[0] != e[1]));
}

#[test]
fn parts_join_faces_through_shared_vertices_and_are_numbered_by_first_face() {
    // Faces 0 and 2 share only vertex 2 (two components through edges, one part); face 1 is
    // apart; vertex 7 is in no face.
    let faces = [[0, 1, 2], [4, 5, 6], [2, 3, 8]];
    let (parts, n) = tvdenoise::topology::vertex_parts(9, &faces);
    assert_eq!(n, 2);
    assert_eq!(parts, vec![0, 1, 0]);
    let t = Topology::new(9, &faces);
    assert_eq!(t.n_components, 3);
    // A cube and a sphere side by side: two parts, each face in its own.
    let cube = generate::cube(3);
    let sphere = generate::sphere(3);
    let off = cube.n_vertices() as u32;
    let mut all = sphere
        .faces
        .iter()
        .map(|f| f.map(|v| v + off))
        .collect::<Vec<_>>();
    all.splice(0..0, cube.faces.iter().copied());
    let (parts, n) =
        tvdenoise::topology::vertex_parts(cube.n_vertices() + sphere.n_vertices(), &all);
    assert_eq!(n, 2);
    assert!(parts[..cube.faces.len()].iter().all(|&p| p == 0));
    assert!(parts[cube.faces.len()..].iter().all(|&p| p == 1));
}
