// A minimal GSR-bench simulator written against roslib@1.3.0 (the browser simulator's library), under Node.
// It connects to a rosbridge server (robosr's agent node), publishes /task_cmd and /scene_graph at 10 Hz,
// and on the k-th /instruction checks it against the script and shows the k-th state, then raises
// /agent_trigger.  Prints one JSON line with what it received.  Usage: node roslib_sim.js URL SCRIPT.json
const ROSLIB = require('roslib');
const fs = require('fs');
const [url, scriptPath] = process.argv.slice(2);
const script = JSON.parse(fs.readFileSync(scriptPath, 'utf8'));  // {task_cmd, initial:{nodes,edges}, steps:[{command, nodes, edges}]}
const ros = new ROSLIB.Ros({url});
const topic = (name, type) => new ROSLIB.Topic({ros, name, messageType: type, queue_size: 10});
const graphT = topic('/scene_graph', 'std_msgs/String');
const taskT = topic('/task_cmd', 'std_msgs/String');
const trigT = topic('/agent_trigger', 'std_msgs/Bool');
const instrT = topic('/instruction', 'std_msgs/String');
const overT = topic('/agent_over', 'std_msgs/String');
let state = script.initial;
const received = [];
let mismatch = null;
const publishGraph = () => graphT.publish(new ROSLIB.Message({data: JSON.stringify({timestamp: Date.now(), nodes: state.nodes, edges: state.edges})}));
const fail = (why) => { console.log(JSON.stringify({error: why, received})); process.exit(2); };
setTimeout(() => fail('timed out'), 20000);
ros.on('error', (e) => fail('connection error: ' + e));
ros.on('connection', () => {
  graphT.advertise(); taskT.advertise(); trigT.advertise();
  instrT.subscribe((m) => {
    const k = received.length;
    received.push(m.data);
    const step = script.steps[k];
    if (!step || step.command !== m.data) { mismatch = mismatch || {k, got: m.data, want: step && step.command}; return; }
    state = {nodes: step.nodes, edges: step.edges};
    publishGraph();
    trigT.publish(new ROSLIB.Message({data: true}));
  });
  overT.subscribe((m) => {
    console.log(JSON.stringify({received, mismatch, over: m.data}));
    ros.close();
    process.exit(mismatch ? 1 : 0);
  });
  setInterval(publishGraph, 100);
  setTimeout(() => taskT.publish(new ROSLIB.Message({data: script.task_cmd})), 500);
});
